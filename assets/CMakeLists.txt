# Generated assets: a deterministic C++/OpenCV program writes textured OBJ+MTL+PNG objects
# (packaged goods, a can, a book, a bottle, distractors) and the table into <build>/assets at
# build time. Nothing generated is committed.
add_executable(siftservo_make_assets generate_assets.cpp)
target_link_libraries(siftservo_make_assets PRIVATE opencv_core opencv_imgproc opencv_imgcodecs
  siftservo_warnings)
target_include_directories(siftservo_make_assets SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
set(SIFTSERVO_ASSET_DIR ${PROJECT_BINARY_DIR}/assets)
add_custom_command(
  OUTPUT ${SIFTSERVO_ASSET_DIR}/catalog.txt
  COMMAND siftservo_make_assets ${SIFTSERVO_ASSET_DIR}
  DEPENDS siftservo_make_assets
  COMMENT "Generating textured assets into ${SIFTSERVO_ASSET_DIR}"
  VERBATIM)
add_custom_target(siftservo_assets ALL DEPENDS ${SIFTSERVO_ASSET_DIR}/catalog.txt)
if(TARGET sim)
  add_dependencies(sim siftservo_assets)
endif()
# Installed with the package: the installed siftservo finds them in PREFIX/share/siftservo/assets.
include(GNUInstallDirs)
# (The folder is also this directory's build folder: only the generated files are installed.)
install(DIRECTORY ${SIFTSERVO_ASSET_DIR}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/siftservo/assets
        FILES_MATCHING PATTERN "*.obj" PATTERN "*.mtl" PATTERN "*.png" PATTERN "catalog.txt"
        PATTERN "CMakeFiles" EXCLUDE)
