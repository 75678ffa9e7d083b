// The contact plugin's laws (private to this plugin).
#pragma once
#include <granframe/plugin.hpp>

namespace granframe::contact {

class ElasticLinear final : public Interaction {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  void compute(Context& ctx, ContactBatch& b) override;
  double normal_stiffness() const override { return kn_; }
  NormalForm normal_form() const override;
  unsigned force_columns() const override { return fn_contact_column; }
  unsigned take_force_columns(const Context& ctx, unsigned may) override;
  void advise_timestep(const Context& ctx, std::vector<TimestepBound>& out) const override;

 private:
  double kn_ = 0;
  bool takes_fn_ = false;  // this step, fn_contact on the pair table is set, not added to
};

class NormalViscous final : public Interaction {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  void setup(Context& ctx) override;
  void compute(Context& ctx, ContactBatch& b) override;
  void advise_timestep(const Context& ctx, std::vector<TimestepBound>& out) const override;
  double normal_damping_ratio() const override { return alpha_; }
  NormalForm normal_form() const override;
  unsigned force_columns() const override { return fn_contact_column; }

 private:
  double alpha_ = 0, kn_ = 0;
  bool clip_ = false;
};

}  // namespace granframe::contact
