# The engine, one library per folder, each depending only on those listed
# before it: util <- geometry <- solver <- nn <- methods <- eval.
add_subdirectory(util)
add_subdirectory(geometry)
add_subdirectory(solver)
add_subdirectory(nn)
add_subdirectory(methods)
add_subdirectory(eval)
