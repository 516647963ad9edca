# regnet_viz: offscreen VTK rendering of figures, point clouds, landscapes, charts.
# VTK stays private: public headers speak core types.
add_library(regnet_viz INTERFACE)
target_link_libraries(regnet_viz INTERFACE regnet_core)
