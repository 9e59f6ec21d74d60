# Modules in dependency order. Each folder declares its own library with supervins_module();
# a module whose folder does not exist yet is skipped, so new modules need no edit here unless
# they are missing from this list.
set(SUPERVINS_MODULES common types io eval camera nn features frontend config imu estimator sim loop pipeline bag)
foreach(module ${SUPERVINS_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
