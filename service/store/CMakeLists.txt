# punctual::store: the HistoryStore interface, its PostgreSQL (libpq) and in-memory
# implementations. The SQL migrations in schema/ are embedded in the library at build time.

# Migrations in the order they are applied; the number before the first '_' is the version.
set(PUNCTUAL_MIGRATIONS
  ${CMAKE_CURRENT_SOURCE_DIR}/../../schema/001_init.sql
  ${CMAKE_CURRENT_SOURCE_DIR}/../../schema/002_capacity_scope.sql
  ${CMAKE_CURRENT_SOURCE_DIR}/../../schema/003_task_snapshot.sql
  ${CMAKE_CURRENT_SOURCE_DIR}/../../schema/004_tasks_partitioned.sql
  ${CMAKE_CURRENT_SOURCE_DIR}/../../schema/005_auxiliary_retention.sql
)

# Passed to the script joined by '|' so that no generator splits the list.
string(REPLACE ";" "|" punctual_migrations_arg "${PUNCTUAL_MIGRATIONS}")
set(punctual_migrations_cpp ${CMAKE_CURRENT_BINARY_DIR}/generated/EmbeddedMigrations.cpp)
add_custom_command(
  OUTPUT ${punctual_migrations_cpp}
  COMMAND ${CMAKE_COMMAND}
    "-DOUTPUT=${punctual_migrations_cpp}"
    "-DMIGRATIONS=${punctual_migrations_arg}"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/EmbedMigrations.cmake
  DEPENDS ${PUNCTUAL_MIGRATIONS} ${CMAKE_CURRENT_SOURCE_DIR}/EmbedMigrations.cmake
  COMMENT "Embedding SQL migrations"
  VERBATIM
)

add_library(punctual_store
  src/HistoryStore.cpp
  src/LeaderLock.cpp
  src/Journal.cpp
  src/JsonWriter.cpp
  src/MemoryHistoryStore.cpp
  src/PgHistoryStore.cpp
  src/PgConnection.cpp
  src/PgProbe.cpp
  src/StoreText.cpp
  src/StoreValidation.cpp
  src/WriteBehindStore.cpp
  ${punctual_migrations_cpp}
)
add_library(punctual::store ALIAS punctual_store)
target_include_directories(punctual_store
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src
)
target_compile_features(punctual_store PUBLIC cxx_std_17)
target_link_libraries(punctual_store
  PUBLIC punctual::core
  PRIVATE PostgreSQL::PostgreSQL nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads
          punctual::warnings
)
set_target_properties(punctual_store PROPERTIES POSITION_INDEPENDENT_CODE ON)
