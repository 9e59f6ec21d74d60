# Modules in dependency order; each folder declares its own library with supervins_module().
foreach(module common io camera)
  add_subdirectory(${module})
endforeach()
