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
