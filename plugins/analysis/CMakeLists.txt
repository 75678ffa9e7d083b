granframe_add_plugin(NAME analysis
  TYPES bonds force_pdf connectivity particle_stress pressure_pdf partial_pressure phases slice self_stress
  SOURCES analysis.cpp bond_observers.cpp stress_observers.cpp map_observers.cpp self_stress.cpp
          self_stress_observer.cpp analysis_plugin.cpp)
