# siftservo servo on recorded frames: the raw frames and the model of a real run are servoed
# again frame by frame; then the errors (a folder without images, a frame of another size).
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${EXE} run ${SOURCE}/scenarios/paper_experiment.yaml --out ${WORK}/run --every 3 --quiet
                RESULT_VARIABLE status OUTPUT_QUIET)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "the run that records the frames failed (${status})")
endif()
file(GLOB frames ${WORK}/run/frames/*.png)
list(LENGTH frames count)
execute_process(COMMAND ${EXE} servo --model ${WORK}/run/models/tea.model --images ${WORK}/run/frames --out ${WORK}/servo
                        --controller decoupled --json
                RESULT_VARIABLE status OUTPUT_VARIABLE json ERROR_VARIABLE errors)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "siftservo servo failed (${status}): ${errors}")
endif()
file(STRINGS ${WORK}/servo/servo.csv rows)
list(LENGTH rows lines)
math(EXPR expected "${count} + 1")
if(NOT lines EQUAL expected)
  message(FATAL_ERROR "servo.csv has ${lines} lines for ${count} frames")
endif()
# The first frame (the paper's start: 50 mm too far, among others) matches the model and the
# controller moves the camera forward (T_z > 0), like the run did.
list(GET rows 1 first)
string(REPLACE ",," ",-," filled "${first}")  # CMake lists drop empty elements
string(REPLACE "," ";" fields "${filled}")
list(GET fields 3 matched)
list(GET fields 12 tz)
if(matched LESS 50 OR NOT tz GREATER 0)
  message(FATAL_ERROR "first frame: ${matched} matched, T_z ${tz} mm: ${first}")
endif()
string(REGEX MATCHALL "\\{\"frame\"" objects "${json}")
list(LENGTH objects n)
if(NOT n EQUAL count)
  message(FATAL_ERROR "--json printed ${n} objects for ${count} frames")
endif()
# Errors: no images; a frame of another size.
file(MAKE_DIRECTORY ${WORK}/empty)
execute_process(COMMAND ${EXE} servo --model ${WORK}/run/models/tea.model --images ${WORK}/empty --out ${WORK}/e1
                RESULT_VARIABLE status ERROR_VARIABLE errors OUTPUT_QUIET)
if(NOT status EQUAL 2 OR NOT errors MATCHES "holds no image files")
  message(FATAL_ERROR "empty folder: ${status} ${errors}")
endif()
file(MAKE_DIRECTORY ${WORK}/big)
file(COPY ${SOURCE}/docs/report/fig3_gamma_error.png DESTINATION ${WORK}/big)
execute_process(COMMAND ${EXE} servo --model ${WORK}/run/models/tea.model --images ${WORK}/big --out ${WORK}/e2
                RESULT_VARIABLE status ERROR_VARIABLE errors OUTPUT_QUIET)
if(NOT status EQUAL 2 OR NOT errors MATCHES "the model was taught at 320x240")
  message(FATAL_ERROR "other size: ${status} ${errors}")
endif()
# From photographs: teach from the run's reference image and a camera file, then servo.
file(WRITE ${WORK}/camera.yaml "fx: 300\ncx: 159.5\ncy: 119.5\n")
execute_process(COMMAND ${EXE} teach --image ${WORK}/run/models/tea_reference.png --camera ${WORK}/camera.yaml
                        --z-ref 0.13 --out ${WORK}/photo --name tea
                RESULT_VARIABLE status OUTPUT_VARIABLE output ERROR_VARIABLE errors)
if(NOT status EQUAL 0 OR NOT output MATCHES "teach tea: [0-9]+ candidates")
  message(FATAL_ERROR "teach --image failed (${status}): ${output} ${errors}")
endif()
execute_process(COMMAND ${EXE} servo --model ${WORK}/photo/tea.model --images ${WORK}/run/frames --out ${WORK}/photo_servo
                        --max-frames 3 RESULT_VARIABLE status ERROR_VARIABLE errors OUTPUT_QUIET)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "servo with the photo-taught model failed (${status}): ${errors}")
endif()
file(WRITE ${WORK}/poses.txt "view1.png 0.01 0 0 0 0\n")
execute_process(COMMAND ${EXE} teach --image ${WORK}/run/models/tea_reference.png --camera ${WORK}/camera.yaml
                        --z-ref 0.13 --views ${WORK}/run/frames --poses ${WORK}/poses.txt --out ${WORK}/photo2
                RESULT_VARIABLE status ERROR_VARIABLE errors OUTPUT_QUIET)
if(NOT status EQUAL 2 OR NOT errors MATCHES "poses.txt:1: expected 'FILE x y z rx ry rz'")
  message(FATAL_ERROR "a short poses line: ${status} ${errors}")
endif()
# An image that declares 30000 x 30000 px in 312 bytes (tests/data/hostile): refused before
# OpenCV decodes it, as a reference image and as a frame of a folder.
execute_process(COMMAND ${EXE} teach --image ${SOURCE}/tests/data/hostile/declares_30000x30000.png --camera ${WORK}/camera.yaml
                        --z-ref 0.13 --out ${WORK}/photo3
                RESULT_VARIABLE status ERROR_VARIABLE errors OUTPUT_QUIET)
if(NOT status EQUAL 2 OR NOT errors MATCHES "--image: .*declares_30000x30000.png: image of 30000 x 30000 px is over the limit \\(16384 px a side, 64 Mpx in all\\)")
  message(FATAL_ERROR "a declared 30000 x 30000 reference image: ${status} ${errors}")
endif()
# `servo --images DIR` on a folder whose one frame is refused: exit 2 and the message PATTERN.
function(expect_refused_frame dir pattern what)
  execute_process(COMMAND ${EXE} servo --model ${WORK}/run/models/tea.model --images ${dir} --out ${dir}_out
                  RESULT_VARIABLE status ERROR_VARIABLE errors OUTPUT_QUIET)
  if(NOT status EQUAL 2 OR NOT errors MATCHES "${pattern}")
    message(FATAL_ERROR "${what}: ${status} ${errors}")
  endif()
endfunction()
file(MAKE_DIRECTORY ${WORK}/huge)
file(COPY ${SOURCE}/tests/data/hostile/declares_30000x30000.png DESTINATION ${WORK}/huge)
expect_refused_frame(${WORK}/huge "--images: .*declares_30000x30000.png: image of 30000 x 30000 px"
                     "a declared 30000 x 30000 frame")
# The same in a PGM (OpenCV's PxM decoder would allocate 900 MB for its 22 bytes), and a .tif
# whose header is not one: neither reaches a decoder.
file(MAKE_DIRECTORY ${WORK}/huge_pgm ${WORK}/broken_tif)
file(COPY ${SOURCE}/tests/data/hostile/declares_30000x30000.pgm DESTINATION ${WORK}/huge_pgm)
expect_refused_frame(${WORK}/huge_pgm "--images: .*declares_30000x30000.pgm: image of 30000 x 30000 px is over the limit"
                     "a declared 30000 x 30000 PGM frame")
file(WRITE ${WORK}/broken_tif/frame.tif "MM not a directory")
expect_refused_frame(${WORK}/broken_tif
                     "--images: .*frame.tif: not a PNG, JPEG, BMP, TIFF or PBM/PGM/PPM image, or its header is broken"
                     "a broken TIFF frame")
# Annotated frames and an mp4 of them, as `run` writes them.
execute_process(COMMAND ${EXE} servo --model ${WORK}/photo/tea.model --images ${WORK}/run/frames --out ${WORK}/annotated
                        --max-frames 4 --every 2 --video
                RESULT_VARIABLE status ERROR_VARIABLE errors OUTPUT_QUIET)
file(GLOB annotated ${WORK}/annotated/annotated/*.png)
file(GLOB plain ${WORK}/annotated/frames/*.png)
list(LENGTH annotated n_annotated)
list(LENGTH plain n_plain)
if(NOT status EQUAL 0 OR NOT n_annotated EQUAL 2 OR NOT n_plain EQUAL 2 OR NOT EXISTS ${WORK}/annotated/servo.mp4)
  message(FATAL_ERROR "servo --every 2 --video: ${status}, ${n_annotated} annotated and ${n_plain} plain frames: ${errors}")
endif()
file(SIZE ${WORK}/annotated/servo.mp4 bytes)
if(bytes LESS 1000 OR NOT errors MATCHES "servo.mp4")
  message(FATAL_ERROR "servo.mp4 has ${bytes} bytes; the command said: ${errors}")
endif()
execute_process(COMMAND ${EXE} servo --model ${WORK}/photo/tea.model --images ${WORK}/run/frames --out ${WORK}/e3
                        --video=clip.avi RESULT_VARIABLE status ERROR_VARIABLE errors OUTPUT_QUIET)
if(NOT status EQUAL 2 OR NOT errors MATCHES "expected a .mp4 file name")
  message(FATAL_ERROR "--video=clip.avi: ${status} ${errors}")
endif()
message(STATUS "servo on ${count} recorded frames: ok")
