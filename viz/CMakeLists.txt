# regnet_viz: offscreen VTK rendering of figures, point clouds, landscapes, charts.
# VTK stays private: public headers speak core types.
find_package(X11 REQUIRED)
add_library(regnet_viz
  color_map.cc
  display.cc
  figure_output.cc
  chart.cc
  figure.cc
  landscape.cc
  pair_warp.cc
  point_cloud.cc
  surface.cc
  vtk_render.cc
)
target_link_libraries(regnet_viz
  PUBLIC regnet_solver
  PRIVATE ${VTK_LIBRARIES} X11::X11
)
vtk_module_autoinit(TARGETS regnet_viz MODULES ${VTK_LIBRARIES})
# vtk_render.h speaks VTK's types: internal to viz.
regnet_install_library(regnet_viz viz EXCLUDE vtk_render.h)
