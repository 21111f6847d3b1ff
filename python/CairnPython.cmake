# Finds the Python the module is built for: the first python3 on PATH that can import
# numpy (a pyenv or venv interpreter without numpy is skipped in favour of Debian's
# /usr/bin/python3), then pybind11. Pass -DPython_EXECUTABLE=... to choose another.
# Sets CAIRN_PYTHON_AVAILABLE.
function(cairn_python_has_numpy result candidate)
  execute_process(COMMAND "${candidate}" -c "import numpy"
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT rc EQUAL 0)
    set(${result} FALSE PARENT_SCOPE)
  endif()
endfunction()

if(NOT Python_EXECUTABLE)
  find_program(CAIRN_PYTHON_WITH_NUMPY NAMES python3 NAMES_PER_DIR
               PATHS /usr/bin VALIDATOR cairn_python_has_numpy)
  if(CAIRN_PYTHON_WITH_NUMPY)
    set(Python_EXECUTABLE "${CAIRN_PYTHON_WITH_NUMPY}")
  endif()
endif()
find_package(Python 3 QUIET COMPONENTS Interpreter Development.Module)
set(CAIRN_PYTHON_AVAILABLE FALSE)
if(Python_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
  if(pybind11_FOUND)
    set(CAIRN_PYTHON_AVAILABLE TRUE)
  endif()
endif()
