# Wheel-only workaround, injected with -DCMAKE_PROJECT_INCLUDE=<this file> by
# build_interfaces.sh when an interface package is built against the ROS 2 pip wheels in a
# venv. Never used by colcon on a standard Jazzy install.
#
# Why: the wheels' exported CMake targets (<pkg>__rosidl_generator_py) carry the include
# paths of the machine that built the wheels (/opt/python/cp311-cp311/include/python3.11 and
# its numpy), which do not exist here; CMake's generate step then fails with "Imported target
# ... includes non-existent path". At the end of the top-level CMakeLists.txt (after every
# find_package) we rewrite those paths to this interpreter's include dirs.
cmake_minimum_required(VERSION 3.21)  # IMPORTED_TARGETS directory property

set(HRC_WHEEL_BUILD_PREFIX "/opt/python/cp311-cp311" CACHE STRING
  "Python prefix hard-coded in the ROS wheels' CMake exports")

function(_hrc_fix_wheel_include_dirs)
  if(NOT Python3_INCLUDE_DIRS OR NOT Python3_NumPy_INCLUDE_DIRS)
    find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
  endif()
  get_directory_property(_targets DIRECTORY "${CMAKE_SOURCE_DIR}" IMPORTED_TARGETS)
  set(_fixed 0)
  foreach(_t IN LISTS _targets)
    get_target_property(_inc ${_t} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT _inc OR NOT _inc MATCHES "${HRC_WHEEL_BUILD_PREFIX}")
      continue()
    endif()
    set(_new "")
    foreach(_d IN LISTS _inc)
      if(_d MATCHES "^${HRC_WHEEL_BUILD_PREFIX}/include/")
        list(APPEND _new ${Python3_INCLUDE_DIRS})
      elseif(_d MATCHES "^${HRC_WHEEL_BUILD_PREFIX}/.*numpy")
        list(APPEND _new ${Python3_NumPy_INCLUDE_DIRS})
      elseif(NOT _d MATCHES "^${HRC_WHEEL_BUILD_PREFIX}")
        list(APPEND _new "${_d}")
      endif()
    endforeach()
    list(REMOVE_DUPLICATES _new)
    set_target_properties(${_t} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_new}")
    math(EXPR _fixed "${_fixed} + 1")
  endforeach()
  message(STATUS "hrc venv fix-ups: rewrote Python include dirs of ${_fixed} imported targets")
endfunction()

cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL _hrc_fix_wheel_include_dirs)
