// Bridge topology and per-face bridge evaluation (MODEL.md §2): volumes from cell water by
// the weight rule, contact angles by the clamped eq. (3), Soulié forces, conduction areas.
#include "wetpack/transport/bridge_network.hpp"

#include <algorithm>
#include <unordered_map>

#include "wetpack/water/bridge_rules.hpp"
#include "wetpack/water/capillary_force.hpp"
#include "wetpack/water/conduction_area.hpp"
#include "wetpack/water/contact_angle.hpp"
#include "wetpack/water/suction.hpp"

namespace wetpack::transport {

void BridgeEval::resize(std::size_t n, bool with_derivatives) {
  for (auto* v : {&V, &theta, &F, &A})
    v->assign(n, 0.0);
  area_fallback.assign(n, 0);
  if (with_derivatives)
    for (auto* v : {&dF_i, &dF_j, &dA_i, &dA_j})
      v->assign(n, 0.0);
  else
    drop_derivatives();
  derivatives = false;
}

void BridgeEval::drop_derivatives() {
  for (auto* v : {&dF_i, &dF_j, &dA_i, &dA_j})
    std::vector<double>().swap(*v);
  derivatives = false;
}

void BridgeEval::assign_values(const BridgeEval& e) {
  V = e.V;
  theta = e.theta;
  F = e.F;
  A = e.A;
  area_fallback = e.area_fallback;
  drop_derivatives();
}

BridgeNetwork::BridgeNetwork(const geometry::CellGraph& graph, const water::WaterParams& params)
    : graph_(&graph), params_(params) {
  const std::size_t nf = graph.n_faces();
  active_.assign(nf, 0);
  theta_.assign(nf, params.theta_min);
  V_ref_.assign(nf, 0.0);
  weight_.resize(nf);
  gap_.resize(nf);
  share_.resize(nf);
  R_i_.resize(nf);
  R_j_.resize(nf);
  owner_cell_.resize(nf);
  soulie_.resize(nf);
  angle_rate_.resize(nf);
  can_form_.resize(nf);
  for (std::size_t i = 0; i < graph.n_owned; ++i)
    for (int f = graph.face_begin[i]; f < graph.face_begin[i + 1]; ++f) {
      const double ri = graph.radius[i], rj = graph.radius[graph.face_cell[f]];
      owner_cell_[f] = static_cast<int>(i);
      R_i_[f] = ri;
      R_j_[f] = rj;
      weight_[f] = water::bridge_weight(ri, rj);
      share_[f] = water::bridge_share(ri, rj);
      angle_rate_[f] = water::angle_rate(ri, rj, params.alpha);
      set_gap(static_cast<std::size_t>(f));
    }
  mirror_.assign(nf, -1);
  for (std::size_t i = 0; i < graph.n_owned; ++i)
    for (int f = graph.face_begin[i]; f < graph.face_begin[i + 1]; ++f) {
      const int j = graph.face_cell[f];
      if (static_cast<std::size_t>(j) >= graph.n_owned || j == static_cast<int>(i))
        continue;
      for (int g = graph.face_begin[j]; g < graph.face_begin[j + 1]; ++g)
        if (graph.face_cell[g] == static_cast<int>(i))
          mirror_[f] = g;
    }
  index_topology();
}

void BridgeNetwork::set_gap(std::size_t f) {
  const double ri = R_i_[f], rj = R_j_[f];
  // ℓ − (R_i + R_j), not ℓ − R_i − R_j: the same bits from either grain's face, so a pair
  // seen from two ranks has the gap a mirrored pair has on one.
  gap_[f] = graph_->face_distance[f] - (ri + rj);
  soulie_[f] = water::soulie_constants(ri, rj, gap_[f], params_.gamma);
  if (params_.force_at_contact)
    soulie_[f].D = 0.0; // the authors' code: every bridge at its contact force
  // forms_bridge's test of the gap alone (without it the pair never forms a bridge).
  const double gap = gap_[f];
  can_form_[f] = gap <= 0.0 || (params_.formation != water::FormationRule::StrictContact &&
                                gap <= params_.formation_gap * std::min(ri, rj));
}

void BridgeNetwork::refresh_geometry() {
  for (std::size_t f = 0; f < gap_.size(); ++f)
    set_gap(f);
  index_topology();
}

void BridgeNetwork::index_topology() {
  evaluated_.clear();
  copied_.clear();
  inactive_.clear();
  formable_.clear();
  active_faces_.clear();
  counted_.clear();
  active_begin_.assign(graph_->n_owned + 1, 0);
  for (std::size_t i = 0; i < graph_->n_owned; ++i) {
    active_begin_[i] = static_cast<int>(active_faces_.size());
    for (int f = graph_->face_begin[i]; f < graph_->face_begin[i + 1]; ++f)
      if (active_[f]) {
        active_faces_.push_back(f);
        if (graph_->gid[i] <= graph_->gid[graph_->face_cell[f]])
          counted_.push_back(f);
      }
  }
  active_begin_[graph_->n_owned] = static_cast<int>(active_faces_.size());
  for (std::size_t f = 0; f < active_.size(); ++f) {
    const int m = mirror_[f];
    if (!active_[f]) {
      inactive_.push_back(static_cast<int>(f));
      if (can_form_[f])
        formable_.push_back(static_cast<int>(f));
    } else if (m >= 0 && m < static_cast<int>(f) && active_[m])
      copied_.push_back(static_cast<int>(f));
    else
      evaluated_.push_back(static_cast<int>(f));
  }
}

void BridgeNetwork::form_initial(std::span<const double> V) {
  for (std::size_t f = 0; f < active_.size(); ++f) {
    const int i = owner_cell_[f], j = graph_->face_cell[f];
    active_[f] = water::forms_bridge(params_.formation, gap_[f], R_i_[f], R_j_[f], V[i], V[j],
                                     params_.formation_gap, params_.formation_water);
    theta_[f] = params_.initial_angle();
  }
  index_topology();
}

int BridgeNetwork::update_topology(std::span<const double> V, const BridgeEval& eval) {
  // Every face once: an active one may rupture, an inactive one may form (each face's test
  // reads only its own state, so the faces are taken list by list; an inactive face whose gap
  // rules out forms_bridge is not asked).
  int changed = 0;
  for (const int f : active_faces_)
    if (water::ruptures(params_.rupture, gap_[f], eval.V[f], eval.theta[f], R_i_[f], R_j_[f])) {
      active_[f] = 0;
      ++changed;
    }
  for (const int f : formable_) {
    const int i = owner_cell_[f], j = graph_->face_cell[f];
    if (water::forms_bridge(params_.formation, gap_[f], R_i_[f], R_j_[f], V[i], V[j],
                            params_.formation_gap, params_.formation_water)) {
      active_[f] = 1;
      theta_[f] = params_.theta_min; // a re-formed bridge restarts at θ_min
      ++changed;
    }
  }
  if (changed > 0)
    index_topology();
  return changed;
}

void BridgeNetwork::weight_sums(std::span<double> W) const {
  for (std::size_t i = 0; i < graph_->n_owned; ++i) {
    double sum = 0.0;
    for (int f = graph_->face_begin[i]; f < graph_->face_begin[i + 1]; ++f)
      if (active_[f])
        sum += weight_[f];
    W[i] = sum;
  }
}

void BridgeNetwork::evaluate(std::span<const double> V, std::span<const double> W,
                             std::span<const double> V_prev, BridgeEval& out) const {
  const std::size_t nf = active_.size();
  if (out.V.size() != nf || out.dF_i.size() != nf)
    out.resize(nf);
  const auto& p = params_;
  // Over the lists of index_topology, as evaluate_values: each face's result reads only its
  // own inputs, and a copied face's mirror (an earlier face) is on the evaluated list, so the
  // numbers are those of one pass over the faces in order.
  for (const int f : evaluated_) {
    const int i = owner_cell_[f], j = graph_->face_cell[f];
    const water::BridgeVolume bv = water::bridge_volume(weight_[f], V[i], W[i], V[j], W[j]);
    const water::AngleDriverIncrement dx =
        water::angle_driver_increment(p.angle_driver, bv.V, V_ref_[f], bv.dV_dVw_i, bv.dV_dVw_j,
                                      V[i] + V[j], V_prev[i] + V_prev[j]);
    const water::AngleUpdate au =
        water::update_contact_angle_at(theta_[f], dx.dX, angle_rate_[f], p.theta_min, p.theta_max);
    const water::CapillaryForce cf =
        p.law == water::BridgeLaw::Soulie
            ? water::soulie_force_at<true>(soulie_[f], bv.V, au.theta)
            : water::bridge_force(p.law, R_i_[f], R_j_[f], gap_[f], bv.V, p.gamma, au.theta);
    const water::ForceWaterGradient fg =
        water::bridge_force_water_gradient(cf, bv, au, p.angle_driver);
    const water::ConductionArea ca = water::conduction_area(p.area, R_i_[f], R_j_[f], gap_[f],
                                                            au.theta, bv.V, graph_->face_area[f]);
    const double dtheta_i = au.dtheta_dX * dx.dX_dVw_i, dtheta_j = au.dtheta_dX * dx.dX_dVw_j;
    out.V[f] = bv.V;
    out.theta[f] = au.theta;
    out.F[f] = cf.F;
    out.dF_i[f] = fg.dF_dVw_i;
    out.dF_j[f] = fg.dF_dVw_j;
    out.A[f] = ca.A;
    out.dA_i[f] = ca.dA_dV * bv.dV_dVw_i + ca.dA_dtheta * dtheta_i;
    out.dA_j[f] = ca.dA_dV * bv.dV_dVw_j + ca.dA_dtheta * dtheta_j;
    out.area_fallback[f] = ca.fallback;
  }
  copy_mirrors_and_clear_inactive(out, true);
  out.derivatives = true;
}

void BridgeNetwork::copy_mirrors_and_clear_inactive(BridgeEval& out, bool derivatives) const {
  for (const int f : copied_) { // the same bridge seen from the other cell: i and j swapped
    const int m = mirror_[f];
    out.V[f] = out.V[m];
    out.theta[f] = out.theta[m];
    out.F[f] = out.F[m];
    out.A[f] = out.A[m];
    out.area_fallback[f] = out.area_fallback[m];
    if (derivatives) {
      out.dF_i[f] = out.dF_j[m];
      out.dF_j[f] = out.dF_i[m];
      out.dA_i[f] = out.dA_j[m];
      out.dA_j[f] = out.dA_i[m];
    }
  }
  for (const int f : inactive_) {
    out.V[f] = out.F[f] = out.A[f] = 0.0;
    out.theta[f] = theta_[f];
    out.area_fallback[f] = 0;
    if (derivatives)
      out.dF_i[f] = out.dF_j[f] = out.dA_i[f] = out.dA_j[f] = 0.0;
  }
}

void BridgeNetwork::evaluate_values(std::span<const double> V, std::span<const double> W,
                                    std::span<const double> V_prev, BridgeEval& out) const {
  // evaluate's arithmetic on its values (one definition of each law: the same functions with
  // their derivative work switched off), over the lists of index_topology.
  const std::size_t nf = active_.size();
  if (out.V.size() != nf)
    out.resize(nf, false);
  if (!out.dF_i.empty() || !out.dA_i.empty())
    out.drop_derivatives();
  const auto& p = params_;
  const bool soulie = p.law == water::BridgeLaw::Soulie;
  for (const int f : evaluated_) {
    const int i = owner_cell_[f], j = graph_->face_cell[f];
    const water::BridgeVolume bv = water::bridge_volume(weight_[f], V[i], W[i], V[j], W[j]);
    const double dX = water::angle_driver_increment(p.angle_driver, bv.V, V_ref_[f], bv.dV_dVw_i,
                                                    bv.dV_dVw_j, V[i] + V[j], V_prev[i] + V_prev[j])
                          .dX;
    const double theta =
        water::update_contact_angle_at(theta_[f], dX, angle_rate_[f], p.theta_min, p.theta_max)
            .theta;
    out.V[f] = bv.V;
    out.theta[f] = theta;
    out.F[f] = soulie
                   ? water::soulie_force_at<false>(soulie_[f], bv.V, theta).F
                   : water::bridge_force(p.law, R_i_[f], R_j_[f], gap_[f], bv.V, p.gamma, theta).F;
    const water::ConductionArea ca = water::conduction_area_value(
        p.area, R_i_[f], R_j_[f], gap_[f], theta, bv.V, graph_->face_area[f]);
    out.A[f] = ca.A;
    out.area_fallback[f] = ca.fallback;
  }
  copy_mirrors_and_clear_inactive(out, false);
}

void BridgeNetwork::commit(const BridgeEval& eval) {
  for (const int f : active_faces_) {
    theta_[f] = eval.theta[f];
    V_ref_[f] = eval.V[f];
  }
}

void BridgeNetwork::rebase(std::span<const double> V, std::span<const double> W) {
  for (std::size_t f = 0; f < active_.size(); ++f) {
    if (!active_[f])
      continue;
    const int i = owner_cell_[f], j = graph_->face_cell[f];
    V_ref_[f] = water::bridge_volume(weight_[f], V[i], W[i], V[j], W[j]).V;
  }
}

void BridgeNetwork::restore(std::span<const BridgeRecord> records) {
  struct PairHash {
    std::size_t operator()(const std::pair<std::int64_t, std::int64_t>& k) const {
      return std::hash<std::int64_t>()(k.first * 1000003 ^ k.second);
    }
  };
  std::unordered_map<std::pair<std::int64_t, std::int64_t>, double, PairHash> by_pair;
  for (const auto& r : records)
    by_pair[{r.gid_a, r.gid_b}] = r.theta;
  for (std::size_t f = 0; f < active_.size(); ++f) {
    const std::int64_t a = graph_->gid[owner_cell_[f]], b = graph_->gid[graph_->face_cell[f]];
    auto it = by_pair.find({std::min(a, b), std::max(a, b)});
    active_[f] = it != by_pair.end();
    theta_[f] = active_[f] ? it->second : params_.theta_min;
  }
  index_topology();
}

std::vector<DirectedBridge> BridgeNetwork::directed_state() const {
  std::vector<DirectedBridge> out;
  out.reserve(active_faces_.size());
  for (std::size_t f = 0; f < active_.size(); ++f)
    if (active_[f])
      out.push_back(
          {graph_->gid[owner_cell_[f]], graph_->gid[graph_->face_cell[f]], theta_[f], V_ref_[f]});
  return out;
}

void BridgeNetwork::restore_directed(std::span<const DirectedBridge> records, bool references) {
  struct PairHash {
    std::size_t operator()(const std::pair<std::int64_t, std::int64_t>& k) const {
      return std::hash<std::int64_t>()(k.first * 1000003 ^ k.second);
    }
  };
  std::unordered_map<std::pair<std::int64_t, std::int64_t>, std::size_t, PairHash> by_face;
  for (std::size_t k = 0; k < records.size(); ++k)
    by_face[{records[k].gid_i, records[k].gid_j}] = k;
  for (std::size_t f = 0; f < active_.size(); ++f) {
    auto it = by_face.find({graph_->gid[owner_cell_[f]], graph_->gid[graph_->face_cell[f]]});
    if (references) {
      if (it != by_face.end())
        V_ref_[f] = records[it->second].V_ref;
      continue;
    }
    active_[f] = it != by_face.end();
    theta_[f] = active_[f] ? records[it->second].theta : params_.theta_min;
  }
  if (!references)
    index_topology();
}

std::int64_t BridgeNetwork::local_bridge_count() const {
  std::int64_t n = 0;
  for (std::size_t f = 0; f < active_.size(); ++f)
    if (active_[f] && graph_->gid[owner_cell_[f]] < graph_->gid[graph_->face_cell[f]])
      ++n;
  return n;
}

} // namespace wetpack::transport
