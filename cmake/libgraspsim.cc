// libgraspsim.so's own source file, empty: the library is the static libraries of the four layers,
// linked whole (cmake/Install.cmake). A shared library target needs one source of its own.
