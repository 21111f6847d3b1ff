# Version string and git commit, baked into core/version.cpp at configure time.
find_package(Git QUIET)
set(CAIRN_GIT_COMMIT "unknown")
if(GIT_FOUND AND EXISTS "${CMAKE_SOURCE_DIR}/.git")
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short=12 HEAD
                  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                  OUTPUT_VARIABLE CAIRN_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                  ERROR_QUIET RESULT_VARIABLE _git_rc)
  if(NOT _git_rc EQUAL 0 OR CAIRN_GIT_COMMIT STREQUAL "")
    set(CAIRN_GIT_COMMIT "unknown")
  endif()
endif()
