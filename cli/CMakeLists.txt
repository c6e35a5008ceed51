# cli: the command-line helpers shared by the `siftservo` command and `siftservo-eval` (CLI11 on
# Debian's libcli11-dev: parsing, exit statuses, UsageError, path checks), and the tool's version.
find_package(CLI11 CONFIG REQUIRED)

# The tool version and the git revision, regenerated at every build (rewritten only on change).
add_custom_target(siftservo_version_source
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/version.cpp -P ${CMAKE_CURRENT_SOURCE_DIR}/version.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/version.cpp
  COMMENT "siftservo version and git revision")
add_library(siftservo_version STATIC ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_dependencies(siftservo_version siftservo_version_source)
target_include_directories(siftservo_version PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

add_library(siftservo_cli STATIC src/cli.cpp)
target_include_directories(siftservo_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(siftservo_cli PUBLIC siftservo_version CLI11::CLI11 PRIVATE siftservo_warnings)
