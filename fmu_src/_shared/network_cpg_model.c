/* The native model of every network CPG FMU (HexapodCpg, QuadrupedCpg): one flexor/extensor
 * OBB per leg of the network compiled in from its file (model_data.h); the semantics of
 * obbcpg.fmi.network_cpg.NetworkCpg. All flexors share r_flexor, all extensors r_extensor;
 * a transition adds dr while s is true (eq. 3). Knows nothing of FMI (model.h). */
#include <stdio.h>
#include <string.h>

#include "cpg_model.h"

static void publish(ModelState *s) {
    const CpgState *c = &s->model.cpg;
    for (int leg = 0; leg < NET_N_LEGS; leg++) {
        s->values.real[NET_VR_FLEXOR[leg]] = c->v[NET_LEG_FLEXOR[leg]] ? 1.0 : 0.0;
        s->values.real[NET_VR_EXTENSOR[leg]] = c->v[NET_LEG_EXTENSOR[leg]] ? 1.0 : 0.0;
    }
    s->values.integer[VR_r_flexor_eff] = (int32_t)c->r[NET_LEG_FLEXOR[0]];
    s->values.integer[VR_r_extensor_eff] = (int32_t)c->r[NET_LEG_EXTENSOR[0]];
}

/* Per-neuron reversibilities from one per group. */
static void per_neuron(long long r_flexor, long long r_extensor, long long r[NET_N_NEURONS]) {
    for (int n = 0; n < NET_N_NEURONS; n++) r[n] = NET_GROUP_OF[n] == 0 ? r_flexor : r_extensor;
}

bool model_start(ModelState *s, ModelWorkspace *w, char msg[MODEL_MESSAGE_MAX]) {
    const ModelValues *v = &s->values;
    if (cpg_check_update_period("update_period", v->real[VR_update_period], msg, MODEL_MESSAGE_MAX)) return false;
    const char *gait = v->string[VR_gait];
    const NetPreset *preset = NULL;
    for (int i = 0; i < NET_N_PRESETS; i++)
        if (strcmp(NET_PRESETS[i].name, gait) == 0) preset = &NET_PRESETS[i];
    if (!preset) {
        snprintf(msg, MODEL_MESSAGE_MAX, "%s: no preset '%s'; valid presets: %s", NET_FILE, gait, NET_PRESET_NAMES);
        return false;
    }
    long long r_flexor = v->integer[VR_r_flexor], r_extensor = v->integer[VR_r_extensor];
    /* NetworkModel.reversibilities -> _check_groups(values, "reversibility") */
    if (cpg_check_reversibility("reversibility.flexor", r_flexor, msg, MODEL_MESSAGE_MAX)) return false;
    if (cpg_check_reversibility("reversibility.extensor", r_extensor, msg, MODEL_MESSAGE_MAX)) return false;
    long long r[NET_N_NEURONS];
    per_neuron(r_flexor, r_extensor, r);
    if (preset->r_flexor != r_flexor || preset->r_extensor != r_extensor) {
        char what[MODEL_MESSAGE_MAX];
        snprintf(what, sizeof what, "%s: preset '%s' with r_flexor = %lld, r_extensor = %lld", NET_FILE, gait,
                 r_flexor, r_extensor);
        if (cpg_check_start(&NET_TOPOLOGY, r, preset->exact, what, NULL, msg, MODEL_MESSAGE_MAX)) return false;
    }
    return cpg_model_start(s, &NET_TOPOLOGY, r, preset->M, msg);
}

ModelStatus model_step(ModelState *s, ModelWorkspace *w, double t, double h, char msg[MODEL_MESSAGE_MAX]) {
    const ModelValues *v = &s->values;
    long long due = cpg_model_due(s, t, h, msg);
    if (due <= 0) return due < 0 ? MODEL_DISCARD : MODEL_OK; /* none: the outputs stay */
    long long r_flexor = cpg_model_in_force(v->integer[VR_r_flexor], v->boolean[VR_s_flexor], v->integer[VR_dr_flexor]);
    long long r_extensor =
        cpg_model_in_force(v->integer[VR_r_extensor], v->boolean[VR_s_extensor], v->integer[VR_dr_extensor]);
    double at = cpg_next_update_time(&s->model.cpg, s->start_time, s->model.period);
    if (!cpg_model_effective("r_flexor", r_flexor, at, msg) || !cpg_model_effective("r_extensor", r_extensor, at, msg))
        return MODEL_DISCARD;
    long long r[NET_N_NEURONS];
    per_neuron(r_flexor, r_extensor, r);
    return cpg_model_step(s, &NET_TOPOLOGY, t, h, r, msg);
}

void model_show_requested(ModelState *s) {
    ModelValues *v = &s->values;
    cpg_model_requested(v->integer[VR_r_flexor], v->boolean[VR_s_flexor], v->integer[VR_dr_flexor],
                        &v->integer[VR_r_flexor_eff]);
    cpg_model_requested(v->integer[VR_r_extensor], v->boolean[VR_s_extensor], v->integer[VR_dr_extensor],
                        &v->integer[VR_r_extensor_eff]);
}

/* The core's checks, and the network's grouping: every flexor has one r, every extensor one. */
bool model_check_state(const ModelState *s, ModelWorkspace *w, char msg[MODEL_MESSAGE_MAX]) {
    const CpgState *c = &s->model.cpg;
    for (int n = 0; n < NET_N_NEURONS; n++)
        if (c->r[n] != c->r[NET_GROUP_OF[n] == 0 ? NET_LEG_FLEXOR[0] : NET_LEG_EXTENSOR[0]]) {
            snprintf(msg, MODEL_MESSAGE_MAX, "reversibilities in force are not one per group");
            return false;
        }
    return cpg_model_check(s, &NET_TOPOLOGY, msg);
}
