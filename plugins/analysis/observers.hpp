// The analysis plugin's observers (private to this plugin): the paper's statistics of bond
// forces, connectivity, particle stresses and their spatial organisation (docs/analysis.md).
#pragma once
#include "analysis.hpp"
#include "self_stress.hpp"

namespace granframe::analysis {

// z, z+, z-: bonds per particle by force sign; bond counts.
class BondsObserver final : public Observer {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  void observe(Context& ctx, ObserverOutput& out) override;

 private:
  BondSettings bonds_;
};

// pdf of fn/f0 over both signs, with exponential fits of each side (paper Figs. 2, 10).
class ForcePdfObserver final : public Observer {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  void observe(Context& ctx, ObserverOutput& out) override;

 private:
  BondSettings bonds_;
  ScaleSettings scale_;
  FitSettings fit_;
  double bin_width_ = 0.1;
};

// rho(k+, k-), rho+(k), rho-(k) (paper Figs. 4, 5, 11).
class ConnectivityObserver final : public Observer {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  void observe(Context& ctx, ObserverOutput& out) override;

 private:
  BondSettings bonds_;
  std::int64_t kmax_ = 0;
};

// Per-particle moment tensor, stress and pressure; the mean stress of the packing (Sec. 5).
class ParticleStressObserver final : public Observer {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  void observe(Context& ctx, ObserverOutput& out) override;

 private:
  StressSettings stress_;
};

// pdf of p_i/p0 with exponential fits of each side (paper Figs. 6, 13).
class PressurePdfObserver final : public Observer {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  void observe(Context& ctx, ObserverOutput& out) override;

 private:
  StressSettings stress_;
  ScaleSettings scale_;
  FitSettings fit_;
  double bin_width_ = 0.1;
};

// Partial pressures p(k+, k-) and z+-(p) (paper Figs. 7, 9, 15).
class PartialPressureObserver final : public Observer {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  void observe(Context& ctx, ObserverOutput& out) override;

 private:
  BondSettings bonds_;
  StressSettings stress_;
  ScaleSettings scale_;
  std::int64_t kmax_ = 0;
  double zp_bin_width_ = 0.25;
};

// Clusters of positive- and negative-pressure particles and whether they span (Sec. 6, 7).
class PhasesObserver final : public Observer {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  void observe(Context& ctx, ObserverOutput& out) override;

 private:
  StressSettings stress_;
  std::optional<double> span_margin_;
};

// Particles and bonds of a slab, for the maps (paper Figs. 3, 8, 12, 14, 16).
class SliceObserver final : public Observer {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  void observe(Context& ctx, ObserverOutput& out) override;

 private:
  StressSettings stress_;
  ScaleSettings scale_;
  int axis_ = 1;
  std::optional<double> position_, thickness_;
};

// The contact forces split into a load-carrying part and a self-equilibrated part, with the
// statistics of each (the question the paper's Sec. 7 leaves open).
class SelfStressObserver final : public Observer {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  void observe(Context& ctx, ObserverOutput& out) override;

 private:
  SplitSettings split_;
  StressSettings stress_;
  ScaleSettings scale_;
  double zero_force_ = 0.0;
  double bin_width_ = 0.1, pressure_bin_width_ = 0.1;
  std::int64_t kmax_ = 0;
};

}  // namespace granframe::analysis
