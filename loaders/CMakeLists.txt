# Data: the dataset formats (io) and the synthetic scene generator (synth).
add_subdirectory(io)
add_subdirectory(synth)
