// Registers the analysis plugin's observers (docs/analysis.md).
#include "observers.hpp"

GRANFRAME_PLUGIN("analysis", "0.1.0", [](granframe::Registry& r) {
  using namespace granframe;
  using namespace granframe::analysis;
  r.add<BondsObserver>("bonds", Kind::observer);
  r.add<ForcePdfObserver>("force_pdf", Kind::observer);
  r.add<ConnectivityObserver>("connectivity", Kind::observer);
  r.add<ParticleStressObserver>("particle_stress", Kind::observer);
  r.add<PressurePdfObserver>("pressure_pdf", Kind::observer);
  r.add<PartialPressureObserver>("partial_pressure", Kind::observer);
  r.add<PhasesObserver>("phases", Kind::observer);
  r.add<SliceObserver>("slice", Kind::observer);
  r.add<SelfStressObserver>("self_stress", Kind::observer);
})
