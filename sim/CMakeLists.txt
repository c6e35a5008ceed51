include(GNUInstallDirs)
# sim: the simulated world (Bullet), textured meshes (assimp), offscreen rendering (EGL + OpenGL),
# scene files (yaml-cpp), frame dumps and videos. Knows nothing of servoing: never links servo.
set(OpenGL_GL_PREFERENCE GLVND)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(assimp REQUIRED)
find_package(yaml-cpp REQUIRED)
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/BulletTarget.cmake)

add_library(sim
  src/types.cpp
  src/mesh.cpp
  src/model_loader.cpp
  src/model_import.cpp
  src/process_guard.cpp
  src/egl_renderer.cpp
  src/egl_context.cpp
  src/gl_programs.cpp
  src/fake_renderer.cpp
  src/world.cpp
  src/world_queries.cpp
  src/clutter.cpp
  src/scene_file.cpp
  src/frame_io.cpp
  src/data_dirs.cpp
)
add_library(siftservo::sim ALIAS sim)
target_include_directories(sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Headers for the project's own libraries only, never public or installed: yaml_reader.hpp
# (yaml-cpp) for the scenario reader, bullet_access.hpp (Bullet) for the gripper.
add_library(siftservo_sim_private INTERFACE)
target_include_directories(siftservo_sim_private INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/private)
target_include_directories(sim SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_include_directories(sim SYSTEM PRIVATE /usr/include/stb)
target_link_libraries(sim
  PUBLIC Eigen3::Eigen opencv_core
  PRIVATE $<BUILD_INTERFACE:siftservo_sim_private> siftservo_plot siftservo::bullet assimp::assimp OpenGL::OpenGL OpenGL::EGL yaml-cpp
          opencv_imgproc opencv_imgcodecs $<BUILD_INTERFACE:siftservo_warnings>)
# Where the generated assets are found at run time (data_dirs.hpp): $SIFTSERVO_ASSET_DIR, the
# installed share folder (assets/CMakeLists.txt installs them there), the build tree.
include(GNUInstallDirs)
target_compile_definitions(sim PRIVATE
  SIFTSERVO_DEFAULT_ASSET_DIR="${PROJECT_BINARY_DIR}/assets"
  SIFTSERVO_INSTALL_ASSET_DIR="${CMAKE_INSTALL_FULL_DATADIR}/siftservo/assets")
if(TARGET siftservo_assets)
  add_dependencies(sim siftservo_assets)
endif()
