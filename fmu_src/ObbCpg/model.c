/* ObbCpg: one oscillatory building block, two coupled neurons i, j (paper Sections II.B,
 * III.A-B); the semantics of fmu_src/ObbCpg/ObbCpg.py. Knows nothing of FMI (model.h). */
#include <stdio.h>
#include <string.h>

#include "../_shared/cpg_model.h"

/* The OBB: neurons i and j, the edge i-j (topology.OBB). */
static const CpgTopology OBB = {2, 1, {"i", "j"}, {{0, 1}}};

static void publish(ModelState *s) {
    const CpgState *c = &s->model.cpg;
    ModelValues *v = &s->values;
    v->real[VR_v_i] = c->v[0] ? 1.0 : 0.0;
    v->real[VR_v_j] = c->v[1] ? 1.0 : 0.0;
    v->real[VR_M_i] = c->M[0][0];
    v->real[VR_M_j] = c->M[0][1];
    v->integer[VR_r_i_eff] = (int32_t)c->r[0];
    v->integer[VR_r_j_eff] = (int32_t)c->r[1];
    CpgEdgeParams p;
    if (cpg_edge_params(c->r[0], c->r[1], &p, NULL, 0) == 0) {
        v->real[VR_theta_i] = p.theta_a;
        v->real[VR_theta_j] = p.theta_b;
        v->real[VR_w_ij] = p.w_ab;
        v->real[VR_w_ji] = p.w_ba;
    }
}

bool model_start(ModelState *s, ModelWorkspace *w, char msg[MODEL_MESSAGE_MAX]) {
    const ModelValues *v = &s->values;
    if (cpg_check_update_period("update_period", v->real[VR_update_period], msg, MODEL_MESSAGE_MAX)) return false;
    const long long r[2] = {v->integer[VR_r_i], v->integer[VR_r_j]};
    const double M[1][2] = {{v->real[VR_M_i_start], v->real[VR_M_j_start]}};
    return cpg_model_start(s, &OBB, r, M, msg);
}

ModelStatus model_step(ModelState *s, ModelWorkspace *w, double t, double h, char msg[MODEL_MESSAGE_MAX]) {
    const ModelValues *v = &s->values;
    long long due = cpg_model_due(s, t, h, msg);
    if (due <= 0) return due < 0 ? MODEL_DISCARD : MODEL_OK; /* none: the outputs stay */
    const long long r[2] = {cpg_model_in_force(v->integer[VR_r_i], v->boolean[VR_s_i], v->integer[VR_dr_i]),
                            cpg_model_in_force(v->integer[VR_r_j], v->boolean[VR_s_j], v->integer[VR_dr_j])};
    double at = cpg_next_update_time(&s->model.cpg, s->start_time, s->model.period);
    if (!cpg_model_effective("r_i", r[0], at, msg) || !cpg_model_effective("r_j", r[1], at, msg)) return MODEL_DISCARD;
    return cpg_model_step(s, &OBB, t, h, r, msg);
}

void model_show_requested(ModelState *s) {
    ModelValues *v = &s->values;
    cpg_model_requested(v->integer[VR_r_i], v->boolean[VR_s_i], v->integer[VR_dr_i], &v->integer[VR_r_i_eff]);
    cpg_model_requested(v->integer[VR_r_j], v->boolean[VR_s_j], v->integer[VR_dr_j], &v->integer[VR_r_j_eff]);
}

bool model_check_state(const ModelState *s, ModelWorkspace *w, char msg[MODEL_MESSAGE_MAX]) { return cpg_model_check(s, &OBB, msg); }
