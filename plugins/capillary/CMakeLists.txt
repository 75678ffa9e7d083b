# The Laplace-Young solver and its shipped table (laplace_young/): plain C++, shared by the plugin,
# the tests and granframe_laplace_young, the tool that writes the table and the Fig. 1 points.
add_library(granframe_laplace_young_solver STATIC laplace_young/solver.cpp laplace_young/table.cpp)
set_target_properties(granframe_laplace_young_solver PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden)
target_compile_features(granframe_laplace_young_solver PUBLIC cxx_std_20)
if(GRANFRAME_WARNINGS)
  target_compile_options(granframe_laplace_young_solver PRIVATE ${GRANFRAME_WARNINGS})
endif()
add_executable(granframe_laplace_young laplace_young/main.cpp)
target_link_libraries(granframe_laplace_young PRIVATE granframe_laplace_young_solver)

granframe_add_plugin(NAME capillary TYPES capillary/richefeu capillary/willett
  SOURCES bridge_law.cpp richefeu.cpp willett.cpp capillary_plugin.cpp)

# capillary/laplace_young: its own library (the shared pieces of the capillary laws compiled in).
granframe_add_plugin(NAME laplace_young TYPES capillary/laplace_young
  SOURCES laplace_young/law.cpp bridge_law.cpp)
target_link_libraries(granframe_plugin_laplace_young PRIVATE granframe_laplace_young_solver)
