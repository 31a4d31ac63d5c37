# Debian 12's OpenImageIO package config lists /usr/include/opencv4 among its include
# directories although OpenCV is only an optional dependency; CMake refuses an imported target
# with a missing include directory. Drop the directories that do not exist.
function(deep_drop_missing_includes target)
  if(NOT TARGET ${target})
    return()
  endif()
  get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT dirs)
    return()
  endif()
  set(kept "")
  foreach(d ${dirs})
    if(EXISTS "${d}" OR d MATCHES "^\\$<")
      list(APPEND kept "${d}")
    endif()
  endforeach()
  set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${kept}")
endfunction()
