# The HistoryStore contract (StoreContractTest.cpp) runs against both implementations:
# in memory as a unit test, and on PostgreSQL, with the PostgreSQL-only tests, as an
# integration test. The PostgreSQL tests reach the server through libpq's PG* variables,
# skip when it is unreachable, and fail instead when PUNCTUAL_REQUIRE_PG=1.
punctual_add_test(punctual_store_tests
  SOURCES
    StoreContractTest.cpp
    WriteBehindStoreTest.cpp
    MemoryHistoryStoreTest.cpp
    JournalTest.cpp
  LIBS punctual::store nlohmann_json::nlohmann_json
)
# JournalTest reads the journal's text forms, internal to the store library.
target_include_directories(punctual_store_tests PRIVATE ${PROJECT_SOURCE_DIR}/service/store/src)

punctual_add_test(punctual_store_pg_tests
  SOURCES
    StoreContractTest.cpp
    PgStoreTest.cpp
    LeaderLockTest.cpp
    PgTestSupport.cpp
    TaskRetentionTest.cpp
    AuxiliaryRetentionTest.cpp
  LIBS punctual::store PostgreSQL::PostgreSQL Threads::Threads
  LABELS integration
)
target_compile_definitions(punctual_store_pg_tests PRIVATE PUNCTUAL_STORE_CONTRACT_PG)
# The batch tests build journal entries and TaskRetentionTest a database of an earlier
# version from the embedded migrations: both internal to the store library.
target_include_directories(punctual_store_pg_tests PRIVATE ${PROJECT_SOURCE_DIR}/service/store/src)
