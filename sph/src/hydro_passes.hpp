#pragma once
// Internal to Hydro: the three passes, each one loop over the particles
// instantiated for a smoothing policy S (hydro_smoothing.hpp) and, for the
// forces, a term set (hydro_terms.hpp). Defined in hydro_density.cpp,
// hydro_gradient.cpp and hydro_force.cpp for the policies listed below.
#include "hydro_smoothing.hpp"
#include "hydro_terms.hpp"
#include "team.hpp"
#include "sphdisc/hydro.hpp"

namespace sphdisc::hydro_detail {

// Eq. 11 (with h_i solved alongside under adaptive h), then Eq. 4.
template <class S>
void density_pass(Particles& p, const typename S::Search& search, const S& s, const HydroConfig& c,
                  const ActiveSet* active, HydroFloors& floors);

// Eq. 18 and the stress of Eqs. 16 and 19 of every particle (`active` is
// honoured, but Hydro passes nullptr: active particles need their inactive
// neighbours' stresses).
template <class S>
void gradient_pass(Particles& p, const typename S::Search& search, const S& s, ViscousState& vs,
                   const HydroConfig& c, const ActiveSet* active);

// The accelerations, d eps/dt and time-step limits of the terms in Terms.
template <class S, class Terms>
void force_pass(Particles& p, const typename S::Search& search, const S& s, ViscousState& vs,
                const HydroConfig& c, const ActiveSet* active);

}  // namespace sphdisc::hydro_detail

// The smoothing policies the passes are instantiated for: X(policy) each.
#define SPHDISC_HYDRO_SMOOTHINGS(X)                                                             \
  X(::sphdisc::hydro_detail::FixedH<::sphdisc::M4CubicSpline>)                                   \
  X(::sphdisc::hydro_detail::FixedH<::sphdisc::WendlandC2>)                                      \
  X(::sphdisc::hydro_detail::FixedH<::sphdisc::WendlandC2Line>)                                  \
  X(::sphdisc::hydro_detail::AdaptiveH<::sphdisc::M4CubicSpline>)                                \
  X(::sphdisc::hydro_detail::AdaptiveH<::sphdisc::WendlandC2>)                                   \
  X(::sphdisc::hydro_detail::AdaptiveH<::sphdisc::WendlandC2Line>)
