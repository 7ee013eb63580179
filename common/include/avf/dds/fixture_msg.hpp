// Conversion between the fixture's parameters and the avf::msg::FixtureParameters message.
#pragma once

#include "avf/dds/types.hpp"
#include "avf/fixture/virtual_fixture.hpp"

namespace avf::dds {

inline void params_to_msg(const fixture::FixtureParams& p, std::uint32_t revision,
                          msg::FixtureParameters& m) {
  m.revision(revision);
  m.shape(static_cast<msg::CorridorShape>(p.shape));
  m.virtual_mass(p.virtual_mass);
  m.virtual_damping(p.virtual_damping);
  m.k_t(p.k_t);
  m.d_t(p.d_t);
  m.k_n(p.k_n);
  m.k_b(p.k_b);
  m.d_n(p.d_n);
  m.d_b(p.d_b);
  m.delta_bar_n(p.delta_bar_n);
  m.delta_bar_b(p.delta_bar_b);
  m.alpha(p.alpha);
  m.f_max(p.f_max);
  m.f_rate_max(p.f_rate_max);
}

// Fields the message does not carry (dt_max, projection_window) keep `base`'s values.
inline fixture::FixtureParams params_from_msg(const msg::FixtureParameters& m,
                                              fixture::FixtureParams base) {
  base.shape = static_cast<fixture::CorridorShape>(m.shape());
  base.virtual_mass = m.virtual_mass();
  base.virtual_damping = m.virtual_damping();
  base.k_t = m.k_t();
  base.d_t = m.d_t();
  base.k_n = m.k_n();
  base.k_b = m.k_b();
  base.d_n = m.d_n();
  base.d_b = m.d_b();
  base.delta_bar_n = m.delta_bar_n();
  base.delta_bar_b = m.delta_bar_b();
  base.alpha = m.alpha();
  base.f_max = m.f_max();
  base.f_rate_max = m.f_rate_max();
  return base;
}

}  // namespace avf::dds
