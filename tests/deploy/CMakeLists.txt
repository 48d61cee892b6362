# deploy/: `cmake --install` into a temporary prefix and run what it installed.
add_test(NAME deploy.install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(deploy.install PROPERTIES LABELS unit TIMEOUT 300)
