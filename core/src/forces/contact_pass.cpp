// The contact model's pass (contact_model.hpp): the scene's laws over a table block by block, the
// geometry loaded once per block and the force sums stored once. The loads and stores of the
// three-component columns are the kernel's vector layer (simd_rows.hpp); the laws' arithmetic is
// their own, compiled for each level by ContactLawOf.
#include <granframe/contact_model.hpp>
#include "forces/simd_rows.hpp"

#include <algorithm>
#include <vector>

namespace granframe {
namespace {

// A block's normals and relative velocities, component by component.
void load_geometry(const ContactTable& t, ContactRows& r, bool wide) {
  const double* normal = reinterpret_cast<const double*>(t.normal.data());
  const double* velocity = reinterpret_cast<const double*>(t.relative_velocity.data());
  if (wide) {
    simd::load_rows3_avx512(normal, r.first, r.size, r.normal);
    simd::load_rows3_avx512(velocity, r.first, r.size, r.velocity);
  } else {
    simd::gather_rows3(normal, nullptr, r.first, r.size, r.normal);
    simd::gather_rows3(velocity, nullptr, r.first, r.size, r.velocity);
  }
}

// The sums the laws start from: 0 for the columns the pass sets, else the table's values.
void load_sums(const ContactTable& t, ContactRows& r, unsigned set) {
  const std::size_t b = r.first, m = r.size;
  const double* fn_contact = t.fn_contact.data() + b;
  const double* fn_cohesion = t.fn_cohesion.data() + b;
  if (set & Interaction::fn_contact_column)
    for (std::size_t k = 0; k < m; ++k) r.fn_contact[k] = 0.0;
  else
    for (std::size_t k = 0; k < m; ++k) r.fn_contact[k] = fn_contact[k];
  if (set & Interaction::fn_cohesion_column)
    for (std::size_t k = 0; k < m; ++k) r.fn_cohesion[k] = 0.0;
  else
    for (std::size_t k = 0; k < m; ++k) r.fn_cohesion[k] = fn_cohesion[k];
  if (set & Interaction::ft_column) {
    for (int a = 0; a < 3; ++a)
      for (std::size_t k = 0; k < m; ++k) r.ft[a][k] = 0.0;
  } else {
    simd::gather_rows3(reinterpret_cast<const double*>(t.ft.data()), nullptr, b, m, r.ft);
  }
}

void store_sums(ContactTable& t, const ContactRows& r, unsigned written, bool wide) {
  const std::size_t b = r.first, m = r.size;
  double* __restrict fn_contact = t.fn_contact.data() + b;
  double* __restrict fn_cohesion = t.fn_cohesion.data() + b;
  if (written & Interaction::fn_contact_column)
    for (std::size_t k = 0; k < m; ++k) fn_contact[k] = r.fn_contact[k];
  if (written & Interaction::fn_cohesion_column)
    for (std::size_t k = 0; k < m; ++k) fn_cohesion[k] = r.fn_cohesion[k];
  if (written & Interaction::ft_column) {
    double* ft = reinterpret_cast<double*>(t.ft.data());
    if (wide) simd::scatter_rows3_avx512(r.ft, ft, b, m);
    else simd::scatter_rows3(r.ft, ft, b, m);
  }
}

// The force sums of one block, kept while a law with a material filter runs.
struct Sums {
  double fn_contact[simd::kBlock], fn_cohesion[simd::kBlock], ft[3][simd::kBlock], acting[simd::kBlock];
};

void run_filtered(const ContactLaw& law, simd::Level level, const Context& ctx, ContactRows& r) {
  const auto& material = ctx.particles.material;
  const int n = law.n_materials;
  std::uint8_t applies[simd::kBlock];
  for (std::size_t k = 0; k < r.size; ++k) {
    const int mi = material[r.i[k]], mj = r.walls ? mi : material[r.j[k]];
    applies[k] = law.material_filter[mi * n + mj] != 0;
  }
  Sums kept;
  std::copy_n(r.fn_contact, r.size, kept.fn_contact);
  std::copy_n(r.fn_cohesion, r.size, kept.fn_cohesion);
  for (int a = 0; a < 3; ++a) std::copy_n(r.ft[a], r.size, kept.ft[a]);
  std::copy_n(r.acting, r.size, kept.acting);
  r.applies = applies;
  law.block(level, ctx, r);
  r.applies = nullptr;
  for (std::size_t k = 0; k < r.size; ++k) {
    if (applies[k]) continue;
    r.fn_contact[k] = kept.fn_contact[k];
    r.fn_cohesion[k] = kept.fn_cohesion[k];
    for (int a = 0; a < 3; ++a) r.ft[a][k] = kept.ft[a][k];
    r.acting[k] = kept.acting[k];
  }
}

void run_rows(Context& ctx, ContactTable& t, bool walls, std::size_t first, std::size_t last,
              std::span<ContactLaw* const> laws, unsigned set, unsigned written, simd::Level level) {
  const bool wide = level == simd::Level::avx512;
  const bool acting = (written & Interaction::acting_flag) != 0;
  ContactRows r(t);
  r.walls = walls;
  std::fill_n(r.acting, ContactRows::kRows, 0.0);  // stays 0 where no law may set it
  for (std::size_t b = first; b < last; b += simd::kBlock) {
    r.first = b;
    r.size = std::min(last, b + simd::kBlock) - b;
    r.gap = t.gap.data() + b;
    r.reduced_mass = t.reduced_mass.data() + b;
    r.i = t.i.data() + b;
    r.j = t.j.data() + b;
    load_geometry(t, r, wide);
    load_sums(t, r, set);
    if (acting)
      for (std::size_t k = 0; k < r.size; ++k) r.acting[k] = 0.0;
    for (const ContactLaw* law : laws) {
      if (walls && !law->acts_on_walls) continue;
      if (law->material_filter.empty()) law->block(level, ctx, r);
      else run_filtered(*law, level, ctx, r);
    }
    store_sums(t, r, written, wide);
    if (acting) {
      std::uint8_t* active = t.active.data() + b;
      for (std::size_t k = wide ? simd::or_flags_avx512(active, r.acting, r.size) : 0; k < r.size; ++k)
        active[k] |= static_cast<std::uint8_t>(r.acting[k] != 0.0);
    }
  }
}

}  // namespace

void run_contact_laws(Context& ctx, ContactTable& t, bool walls, std::size_t begin, std::size_t end,
                      std::span<ContactLaw* const> laws, unsigned set, unsigned written) {
  if (end <= begin || laws.empty()) return;
  const simd::Level level = simd::level();
  // Each thread on the kernel's share of the rows (ContactTable::thread_rows): a block writes only
  // its own rows, so the split changes where the work runs, never the numbers.
  simd::for_ranges(begin, end, walls ? end - begin : 4096, walls ? std::vector<std::size_t>{} : t.thread_rows,
                   [&](std::size_t first, std::size_t last) {
                     // The pass's own loops (loads, stores, sums) compiled for the level too.
                     simd::run(level, [&] { run_rows(ctx, t, walls, first, last, laws, set, written, level); });
                   });
}

void ContactLaw::compute(Context& ctx, ContactBatch& batch) {
  prepare(ctx);
  ContactLaw* self = this;
  run_contact_laws(ctx, batch.table, batch.walls, batch.begin, batch.end, std::span<ContactLaw* const>(&self, 1), 0u,
                   writes());
}

}  // namespace granframe
