granframe_add_plugin(NAME body TYPES body/gravity SOURCES gravity.cpp)
