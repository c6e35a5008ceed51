# A video whose encoder fails is an output error (exit 3, "FILE: cannot write the video: ..."),
# not bad input: an `ffmpeg` first on PATH that lists libx264 and then fails to encode.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK}/bin)
file(WRITE ${WORK}/bin/ffmpeg "#!/bin/sh\ncase \"$*\" in *-encoders*) echo ' V....D libx264 H.264'; exit 0;; esac\nhead -c 1000 >/dev/null\nexit 1\n")
file(CHMOD ${WORK}/bin/ffmpeg PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE)
execute_process(COMMAND ${CMAKE_COMMAND} -E env "PATH=${WORK}/bin:$ENV{PATH}"
                        ${EXE} render ${SOURCE}/scenarios/paper_experiment.yaml --out ${WORK}/r.png --video --frames 3
                RESULT_VARIABLE status ERROR_VARIABLE errors OUTPUT_QUIET)
if(NOT status EQUAL 3 OR NOT errors MATCHES "r.mp4: cannot write the video: ffmpeg")
  message(FATAL_ERROR "render with a failing ffmpeg: status ${status}: ${errors}")
endif()
