// The residual terms of the water transport (MODEL.md §4–§5); see residual_terms.hpp for the
// equations. Each term loops over its own faces, evaluates the flux law of water_flux.hpp and
// records its per-face flux and derivatives; its time is a PetscLogEvent of its own.
#include "wetpack/transport/residual_terms.hpp"

#include <petscsys.h>

#include <algorithm>

#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/transport/water_flux.hpp"

namespace wetpack::transport {
PetscLogEvent term_event(const char* name) {
  static PetscClassId cid = [] {
    PetscClassId id = 0;
    WP_PETSC(PetscClassIdRegister("wetpack transport", &id));
    return id;
  }();
  PetscLogEvent e = 0;
  WP_PETSC(PetscLogEventRegister(name, cid, &e));
  return e;
}

EventScope::EventScope(PetscLogEvent e) : e_(e) {
  WP_PETSC(PetscLogEventBegin(e_, 0, 0, 0, 0));
}
EventScope::~EventScope() {
  PetscLogEventEnd(e_, 0, 0, 0, 0);
}

namespace {
PetscLogEvent internal_flux_event() {
  static const PetscLogEvent e = term_event("WpInternalFlux");
  return e;
}
PetscLogEvent fixed_flux_event() {
  static const PetscLogEvent e = term_event("WpFixedFlux");
  return e;
}
PetscLogEvent reservoir_event() {
  static const PetscLogEvent e = term_event("WpReservoir");
  return e;
}
} // namespace

void FaceFluxes::reset(std::size_t n_faces, std::size_t n_owned, bool limited) {
  for (auto* v : {&Q, &dQ_dpsi_i, &dQ_dpsi_j, &dQ_dA})
    v->assign(n_faces, 0.0);
  for (auto* v : {&dQ_dV_i, &dQ_dV_j})
    if (limited)
      v->assign(n_faces, 0.0);
    else
      std::vector<double>().swap(*v);
  used.assign(n_faces, 0);
  source.assign(n_owned, 0.0);
  derivatives = true;
}

namespace {
void drop_face_derivatives(FaceFluxes& ff) {
  for (auto* v : {&ff.dQ_dpsi_i, &ff.dQ_dpsi_j, &ff.dQ_dA, &ff.dQ_dV_i, &ff.dQ_dV_j})
    std::vector<double>().swap(*v);
  std::vector<std::uint8_t>().swap(ff.used);
  ff.derivatives = false;
}
} // namespace

void FaceFluxes::reset_values(std::size_t n_faces, std::size_t n_owned) {
  if (derivatives || !dQ_dA.empty() || !used.empty())
    drop_face_derivatives(*this);
  Q.assign(n_faces, 0.0);
  source.assign(n_owned, 0.0);
}

void FaceFluxes::assign_values(const FaceFluxes& f) {
  Q = f.Q;
  source = f.source;
  drop_face_derivatives(*this);
}

InternalFluxTerm::InternalFluxTerm(const geometry::CellGraph& graph, const BoundaryFaces& faces,
                                   double K0, double rho_g, const FluxLimits& limits)
    : K0_(K0), rho_g_(rho_g), limits_(limits), face_(faces.interior()) {
  std::vector<int> owner(graph.n_faces(), 0);
  for (std::size_t i = 0; i < graph.n_owned; ++i)
    std::fill(owner.begin() + graph.face_begin[i], owner.begin() + graph.face_begin[i + 1],
              static_cast<int>(i));
  cell_.reserve(face_.size());
  dz_.reserve(face_.size());
  interior_index_.assign(graph.n_faces(), -1);
  for (const int f : face_) {
    interior_index_[f] = static_cast<int>(cell_.size());
    cell_.push_back(owner[static_cast<std::size_t>(f)]);
    dz_.push_back(-graph.face_distance[f] * graph.face_normal[f].z);
  }
}

void InternalFluxTerm::refresh_geometry(const geometry::CellGraph& graph) {
  for (std::size_t k = 0; k < face_.size(); ++k) {
    const int f = face_[k];
    dz_[k] = -graph.face_distance[f] * graph.face_normal[f].z;
  }
}

template <bool Derivatives>
void InternalFluxTerm::apply(const TermState& s, FaceFluxes& out) const {
  EventScope scope(internal_flux_event()); // one event for both instantiations
  const auto& g = s.graph;
  // Each face's flux is its own (Q[f] = 0 + Q), so the faces may be taken in any order: the
  // interior faces checked for a bridge, or (values alone) the active faces checked for being
  // interior.
  const std::size_t n = Derivatives ? face_.size() : s.bridges.active_faces().size();
  for (std::size_t m = 0; m < n; ++m) {
    std::size_t f = 0;
    int k = 0;
    if constexpr (Derivatives) {
      k = static_cast<int>(m);
      f = static_cast<std::size_t>(face_[m]);
      if (!s.bridges.active(f))
        continue;
    } else {
      f = static_cast<std::size_t>(s.bridges.active_faces()[m]);
      k = interior_index_[f];
      if (k < 0)
        continue;
      // Q_ji = −Q_ij bit for bit when the two faces' ℓ agree and their Δz are opposite bit
      // for bit (water_flux and limit_interior are odd in the swap of the two sides, and a
      // bridge's area is evaluated once for both faces): a face whose mirror came earlier in
      // the active list then takes its flux negated instead of computing it again. Q of an
      // interior face is this term's alone (0 + Q).
      const int mf = s.bridges.mirror(f);
      if (mf >= 0 && static_cast<std::size_t>(mf) < f) {
        const auto m = static_cast<std::size_t>(mf);
        const int km = interior_index_[m];
        if (km >= 0 && s.bridges.active(m) && g.face_distance[m] == g.face_distance[f] &&
            dz_[static_cast<std::size_t>(km)] == -dz_[static_cast<std::size_t>(k)]) {
          out.Q[f] += -out.Q[m];
          continue;
        }
      }
    }
    const int i = cell_[k], j = g.face_cell[f];
    const FaceFlux q =
        water_flux(K0_, s.eval.A[f], g.face_distance[f], s.psi[i], s.psi[j], rho_g_, dz_[k]);
    if (!limits_.on) {
      if constexpr (Derivatives)
        out.add(f, q.Q, q.dQ_dpsi_i, q.dQ_dpsi_j, q.dQ_dA);
      else
        out.Q[f] += q.Q;
      continue;
    }
    const LimitedFlux l = limit_interior(limits_, q.Q, s.V[i], void_[i], s.V[j], void_[j]);
    if constexpr (Derivatives)
      out.add_limited(f, l, q.dQ_dpsi_i, q.dQ_dpsi_j, q.dQ_dA);
    else
      out.Q[f] += l.Q;
  }
}

template void InternalFluxTerm::apply<true>(const TermState&, FaceFluxes&) const;
template void InternalFluxTerm::apply<false>(const TermState&, FaceFluxes&) const;

template <bool Derivatives>
void FixedFluxBoundary::apply(const TermState& s, FaceFluxes& out) const {
  EventScope scope(fixed_flux_event()); // one event for both instantiations
  for (const BoundaryFace& b : set_->faces) {
    const auto f = static_cast<std::size_t>(b.face);
    if (!s.bridges.active(f))
      continue;
    const FaceFlux q = fixed_flux(K0_, s.eval.A[f], delta_p_, sign_);
    if (!limits_.on) {
      if constexpr (Derivatives)
        out.add(f, q.Q, q.dQ_dpsi_i, q.dQ_dpsi_j, q.dQ_dA);
      else
        out.Q[f] += q.Q;
      continue;
    }
    const LimitedFlux l =
        limit_boundary(limits_, q.Q, sign_ > 0, s.V[b.cell], s.graph.void_volume[b.cell]);
    if constexpr (Derivatives)
      out.add_limited(f, l, q.dQ_dpsi_i, q.dQ_dpsi_j, q.dQ_dA);
    else
      out.Q[f] += l.Q;
  }
}

template void FixedFluxBoundary::apply<true>(const TermState&, FaceFluxes&) const;
template void FixedFluxBoundary::apply<false>(const TermState&, FaceFluxes&) const;

template <bool Derivatives>
void ReservoirBoundary::apply(const TermState& s, FaceFluxes& out) const {
  EventScope scope(reservoir_event()); // one event for both instantiations
  for (const BoundaryFace& b : set_->faces) {
    const auto f = static_cast<std::size_t>(b.face);
    if (!s.bridges.active(f))
      continue;
    // The reservoir sits at the cell's height: no gravity head, and ψ_res is held fixed.
    const FaceFlux q =
        water_flux(K0_, s.eval.A[f], s.graph.face_distance[f], s.psi[b.cell], psi_res_, 0.0, 0.0);
    if constexpr (Derivatives)
      out.add(f, q.Q, q.dQ_dpsi_i, 0.0, q.dQ_dA);
    else
      out.Q[f] += q.Q;
  }
}

template void ReservoirBoundary::apply<true>(const TermState&, FaceFluxes&) const;
template void ReservoirBoundary::apply<false>(const TermState&, FaceFluxes&) const;

void HomogeneousSource::add(const geometry::CellGraph& graph, FaceFluxes& out) const {
  static const PetscLogEvent event = term_event("WpHomogSource");
  EventScope scope(event);
  for (std::size_t i = 0; i < graph.n_owned; ++i)
    out.source[i] += rate_ * graph.void_volume[i] / void_total_;
}

} // namespace wetpack::transport
