// The contact plugin's laws (private to this plugin).
#pragma once
#include <granframe/contact_model.hpp>
#include <granframe/plugin.hpp>

namespace granframe::contact {

class ElasticLinear final : public ContactLawOf<ElasticLinear> {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  double normal_stiffness() const override { return kn_; }
  unsigned writes() const override { return fn_contact_column; }
  void rows(const Context& ctx, ContactRows& r) const;
  void advise_timestep(const Context& ctx, std::vector<TimestepBound>& out) const override;

 private:
  double kn_ = 0;
};

class NormalViscous final : public ContactLawOf<NormalViscous> {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  void setup(Context& ctx) override;
  void prepare(Context& ctx) override;
  unsigned writes() const override { return fn_contact_column; }
  void rows(const Context& ctx, ContactRows& r) const;
  void advise_timestep(const Context& ctx, std::vector<TimestepBound>& out) const override;
  double normal_damping_ratio() const override { return alpha_; }

 private:
  double alpha_ = 0, kn_ = 0;
  bool clip_ = false;
  int pair_root_ = -1, wall_root_ = -1;  // state columns: sqrt of each row's reduced mass
  std::uint64_t pair_generation_ = ~std::uint64_t{0}, wall_generation_ = ~std::uint64_t{0};
};

}  // namespace granframe::contact
