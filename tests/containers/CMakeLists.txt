# tests/containers: the integration test in containers (PostgreSQL, punctual-service, a DDS
# discovery server, two simulated fleets and a monitor, each in its own container on a podman
# network of its own; later a PostgreSQL standby that is promoted and a second discovery
# server). It builds the images from this build's `cmake --install` output, so it
# needs the installed executables built; it fails, never skips, without podman or root.
add_test(NAME containers.stack
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/containers_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(containers.stack PROPERTIES LABELS containers TIMEOUT 900 RUN_SERIAL TRUE)
