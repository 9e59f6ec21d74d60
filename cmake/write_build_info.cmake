# Writes OUT (build_info.cpp) from IN with the source's `git describe --always --dirty`, at every
# build (the supervins_build_info target). configure_file leaves OUT untouched when nothing
# changed, so a build recompiles it only after a commit, a checkout or a change of the dirty state.
set(SUPERVINS_GIT_DESCRIBE "unknown")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty
                  WORKING_DIRECTORY ${SOURCE_DIR} RESULT_VARIABLE git_rc
                  OUTPUT_VARIABLE git_describe OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(git_rc EQUAL 0 AND git_describe)
    set(SUPERVINS_GIT_DESCRIBE "${git_describe}")
  endif()
endif()
configure_file(${IN} ${OUT} @ONLY)
