/* instance.c -- the instance machinery fmi2.c and fmi3.c share (instance.h). */
#include "instance.h"

#include <math.h>
#include <stdarg.h>

#include "numfmt.h"

static const char *mode_name(Mode mode) {
    switch (mode) {
    case MODE_INSTANTIATED: return "Instantiated";
    case MODE_INITIALIZATION: return "Initialization Mode";
    case MODE_STEP: return "Step Mode";
    case MODE_TERMINATED: return "Terminated";
    default: return "Error (after a refused call)";
    }
}

const char *type_name(ModelType type) {
    static const char *names[] = {"Real", "Integer", "Boolean", "String"};
    return names[type];
}

void logf_(Instance *inst, int status, const char *format, ...) {
    if (!inst->log || (status < ST_DISCARD && !inst->logging)) return;
    char text[MODEL_MESSAGE_MAX], line[MODEL_MESSAGE_MAX + 192];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    snprintf(line, sizeof line, "%s '%s': %s", MODEL_IDENTIFIER_STR, inst->name ? inst->name : "?", text);
    inst->log(inst, status, status >= ST_DISCARD ? "logStatusError" : "logEvents", line);
}

bool allowed(Instance *inst, const char *function, unsigned modes) {
    if (!inst) return false;
    if (inst->mode & modes) return true;
    logf_(inst, ST_ERROR, "%s is not allowed in %s", function, mode_name(inst->mode));
    return false;
}


/* Start values into s->values (model_config_start), outputs as the model shows them
 * before initialisation (the start values always start; same as the Python flavour's
 * published start), s->model zeroed: a model not started is all zero bytes. */
static void model_reset(ModelState *s, ModelWorkspace *w) {
    memset(&s->values, 0, sizeof s->values);
    memset(&s->model, 0, sizeof s->model);
    model_config_start(&s->values);
    char msg[MODEL_MESSAGE_MAX];
    model_start(s, w, msg);
    memset(&s->model, 0, sizeof s->model);
}

void instance_free(Instance *inst) {
    if (!inst) return;
#ifdef MODEL_HAS_WORKSPACE
    model_workspace_free(inst->workspace);
#endif
    free(inst->name);
    free(inst->callbacks);
    free(inst);
}

Instance *instance_new(const char *name, LogFunction log, void *logger, void *environment,
                       const void *callbacks, size_t callbacks_size, bool logging) {
    Instance *inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    inst->name = malloc(strlen(name ? name : "") + 1);
    if (callbacks) inst->callbacks = malloc(callbacks_size);
    if (!inst->name || (callbacks && !inst->callbacks)) {
        instance_free(inst);
        return NULL;
    }
    strcpy(inst->name, name ? name : "");
    if (callbacks) memcpy(inst->callbacks, callbacks, callbacks_size);
    inst->log = log;
    inst->logger = logger;
    inst->environment = environment;
    inst->logging = logging;
    inst->mode = MODE_INSTANTIATED;
#ifdef MODEL_HAS_WORKSPACE
    char msg[MODEL_MESSAGE_MAX] = "";
    inst->workspace = model_workspace_new(msg);
    if (!inst->workspace) {
        logf_(inst, ST_ERROR, "%s; instantiation refused", msg);
        instance_free(inst);  /* its name and its copy of the callbacks */
        return NULL;
    }
#endif
    model_reset(&inst->s, inst->workspace);
    inst->s.start_time = inst->s.time = 0.0;
    inst->s.started = false;
    return inst;
}

void instance_reset(Instance *inst) {
    memset(&inst->s, 0, sizeof inst->s);
    model_reset(&inst->s, inst->workspace);
    inst->s.start_time = inst->s.time = 0.0;
    inst->s.started = false;
    inst->mode = MODE_INSTANTIATED;
}

/* Check one vr for a get or set of `type`; logs and returns false when it is not one. */
static bool check_vr(Instance *inst, const char *function, uint32_t vr, ModelType type) {
    if (vr >= N_VARIABLES) {
        logf_(inst, ST_ERROR, "%s: no variable has value reference %u (0..%d)", function, (unsigned)vr,
              N_VARIABLES - 1);
        return false;
    }
    if (MODEL_VARIABLES[vr].type != type) {
        logf_(inst, ST_ERROR, "%s: %s (value reference %u) is a %s, not a %s", function,
              MODEL_VARIABLES[vr].name, (unsigned)vr, type_name(MODEL_VARIABLES[vr].type), type_name(type));
        return false;
    }
    return true;
}

/* May vr be set now? Parameters before initialisation ends, inputs until termination. */
static bool check_settable(Instance *inst, const char *function, uint32_t vr) {
    const ModelVariable *v = &MODEL_VARIABLES[vr];
    if (v->causality == MODEL_OUTPUT) {
        logf_(inst, ST_ERROR, "%s: %s is an output and cannot be set", function, v->name);
        return false;
    }
    unsigned modes = v->causality == MODEL_PARAMETER ? (MODE_INSTANTIATED | MODE_INITIALIZATION)
                                                     : (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP);
    if (!(inst->mode & modes)) {
        logf_(inst, ST_ERROR, "%s: %s (%s) cannot be set in %s", function, v->name,
              v->causality == MODEL_PARAMETER ? "a fixed parameter" : "an input", mode_name(inst->mode));
        return false;
    }
    return true;
}

int check_access(Instance *inst, const char *function, const uint32_t vr[], size_t n, const void *values,
                 ModelType type, bool set) {
    if (!allowed(inst, function, set ? SET_MODES : GET_SET_MODES)) return ST_ERROR;
    if (n == 0) return ST_OK;
    if (!vr || !values) {
        logf_(inst, ST_ERROR, "%s: %s is NULL", function, vr ? "values" : "valueReferences");
        return ST_ERROR;
    }
    for (size_t i = 0; i < n; i++) {
        if (inst->time_variable && vr[i] == N_VARIABLES) { /* FMI 3: time, after the declared variables */
            if (type == MODEL_REAL && !set) continue;
            logf_(inst, ST_ERROR, "%s: time (value reference %u) is the independent variable: a Float64, not set",
                  function, (unsigned)vr[i]);
            return ST_ERROR;
        }
        if (!check_vr(inst, function, vr[i], type)) return ST_ERROR;
        if (set && !check_settable(inst, function, vr[i])) return ST_ERROR;
    }
    return ST_OK;
}

int set_string(Instance *inst, const char *function, uint32_t vr, const char *value) {
    if (!value) {
        logf_(inst, ST_ERROR, "%s: %s = NULL: a string is needed", function, MODEL_VARIABLES[vr].name);
        return ST_ERROR;
    }
    if (strlen(value) >= MODEL_STRING_MAX) {
        logf_(inst, ST_ERROR, "%s: %s: a value of %zu bytes is longer than %d", function, MODEL_VARIABLES[vr].name,
              strlen(value), MODEL_STRING_MAX - 1);
        return ST_ERROR;
    }
    strcpy(inst->s.values.string[vr], value);
    return ST_OK;
}

/* -- the life cycle shared by both versions -------------------------------------------- */
int instance_exit_initialization(Instance *inst, const char *function) {
    if (!allowed(inst, function, MODE_INITIALIZATION)) return ST_ERROR;
    char msg[MODEL_MESSAGE_MAX] = "";
    if (!model_start(&inst->s, inst->workspace, msg)) {
        inst->s.started = false;
        memset(&inst->s.model, 0, sizeof inst->s.model);
        model_show_requested(&inst->s);
        inst->mode = MODE_ERROR;
        logf_(inst, ST_ERROR, "%s; initialisation refused", msg);
        return ST_ERROR;
    }
    inst->s.started = true;
    inst->s.time = inst->s.start_time;
    inst->mode = MODE_STEP;
    return ST_OK;
}

/* Is (t, h) a communication step from the instance's time? One line in msg if not. */
static bool step_arguments(const Instance *inst, double t, double h, char msg[MODEL_MESSAGE_MAX]) {
    char a[NUMFMT_SIZE], b[NUMFMT_SIZE];
    double now = inst->s.time;
    if (!isfinite(t))
        snprintf(msg, MODEL_MESSAGE_MAX, "currentCommunicationPoint = %s: must be finite", numfmt_repr(a, t));
    else if (!(isfinite(h) && h > 0))
        snprintf(msg, MODEL_MESSAGE_MAX, "communicationStepSize = %s: must be finite and > 0", numfmt_repr(a, h));
    else if (!(fabs(t - now) <= MODEL_TIME_TOLERANCE * fmax(fabs(now), h)))
        snprintf(msg, MODEL_MESSAGE_MAX, "currentCommunicationPoint = %s s: the instance is at t = %s s",
                 numfmt_repr(a, t), numfmt_repr(b, now));
    else
        return true;
    return false;
}

int instance_do_step(Instance *inst, const char *function, double t, double h) {
    if (!allowed(inst, function, MODE_STEP)) return ST_ERROR;
    char msg[MODEL_MESSAGE_MAX] = "";
    if (!step_arguments(inst, t, h, msg)) {
        logf_(inst, ST_DISCARD, "%s; step from t = %g s refused, state kept", msg, t);
        return ST_DISCARD;
    }
    ModelStatus status = model_step(&inst->s, inst->workspace, t, h, msg);
    if (status == MODEL_OK) {
        inst->s.time = t + h;
        return ST_OK;
    }
    if (status == MODEL_DISCARD) {
        logf_(inst, ST_DISCARD, "%s; step from t = %g s refused, state kept", msg, t);
        return ST_DISCARD;
    }
    inst->mode = MODE_ERROR;
    logf_(inst, ST_ERROR, "%s; step from t = %g s failed", msg, t);
    return ST_ERROR;
}

static void saved_header(ModelStateHeader *h) {
    memset(h, 0, sizeof *h);
    memcpy(h->magic, MODEL_STATE_MAGIC, sizeof h->magic);
    strncpy(h->identifier, MODEL_IDENTIFIER_STR, sizeof h->identifier - 1);
    strncpy(h->token, INSTANTIATION_TOKEN, sizeof h->token - 1);
    h->version = 1;
    h->size = (uint32_t)sizeof(ModelState);
}

bool saved_valid(Instance *inst, const char *function, const SavedState *saved) {
    ModelStateHeader expected;
    saved_header(&expected);
    const ModelStateHeader *h = &saved->header;
    if (memcmp(h->magic, expected.magic, sizeof h->magic) != 0) {
        logf_(inst, ST_ERROR, "%s: not an FMU state of an obbcpg FMU", function);
        return false;
    }
    if (memcmp(h->identifier, expected.identifier, sizeof h->identifier) != 0 ||
        memcmp(h->token, expected.token, sizeof h->token) != 0 || h->version != expected.version ||
        h->size != expected.size) {
        char other[sizeof h->identifier + 1];
        memcpy(other, h->identifier, sizeof h->identifier);
        other[sizeof h->identifier] = '\0';
        logf_(inst, ST_ERROR, "%s: a state of %s (%u bytes), not of this %s build; refused", function, other,
              (unsigned)h->size, MODEL_IDENTIFIER_STR);
        return false;
    }
    if (saved->mode != MODE_INSTANTIATED && saved->mode != MODE_INITIALIZATION && saved->mode != MODE_STEP &&
        saved->mode != MODE_TERMINATED && saved->mode != MODE_ERROR) {
        logf_(inst, ST_ERROR, "%s: corrupt FMU state (mode %u)", function, (unsigned)saved->mode);
        return false;
    }
    return true;
}

bool saved_check(Instance *inst, const char *function, const SavedState *saved) {
    if (!saved_valid(inst, function, saved)) return false;
    const ModelState *s = &saved->s;
    char msg[MODEL_MESSAGE_MAX] = "";
    unsigned char started;
    memcpy(&started, &s->started, 1); /* a bool holding 2..255 is not read as one */
    Mode mode = (Mode)saved->mode;
    bool ok = false;
    if (saved->reserved != 0 || started > 1 || (started && (mode & (MODE_INSTANTIATED | MODE_INITIALIZATION))) ||
        (!started && (mode & (MODE_STEP | MODE_TERMINATED))))
        snprintf(msg, sizeof msg, "mode %u with started = %u", (unsigned)saved->mode, (unsigned)started);
    else if (!isfinite(s->start_time) || !isfinite(s->time) || (started ? s->time < s->start_time : s->time != s->start_time))
        snprintf(msg, sizeof msg, "start time %g s, time %g s", s->start_time, s->time);
    else
        ok = true;
    for (int vr = 0; ok && vr < N_VARIABLES; vr++) {
        const ModelVariable *v = &MODEL_VARIABLES[vr];
        unsigned char boolean;
        memcpy(&boolean, &s->values.boolean[vr], 1);
        const char *text = s->values.string[vr];
        bool zero_string = true;
        for (int i = 0; i < MODEL_STRING_MAX; i++) zero_string = zero_string && text[i] == 0;
        double zero = 0.0;
        bool real_ok = v->type == MODEL_REAL ? (v->causality != MODEL_OUTPUT || isfinite(s->values.real[vr]))
                                              : memcmp(&s->values.real[vr], &zero, sizeof zero) == 0;
        bool integer_ok = v->type == MODEL_INTEGER || s->values.integer[vr] == 0;
        bool boolean_ok = v->type == MODEL_BOOLEAN ? boolean <= 1 : boolean == 0;
        bool string_ok = v->type == MODEL_STRING ? memchr(text, 0, MODEL_STRING_MAX) != NULL : zero_string;
        if (!(real_ok && integer_ok && boolean_ok && string_ok)) {
            snprintf(msg, sizeof msg, "variable %s (value reference %d) out of range", v->name, vr);
            ok = false;
        }
    }
    if (ok && !started) {
        const unsigned char *model = (const unsigned char *)&s->model;
        for (size_t i = 0; ok && i < sizeof s->model; i++) ok = model[i] == 0;
        if (!ok) snprintf(msg, sizeof msg, "a model not started holds data");
    }
    if (ok && started) ok = model_check_state(s, inst->workspace, msg);
    if (ok && started) {
        ModelState *shown = malloc(sizeof *shown); /* can be large: not on the stack */
        ok = shown != NULL;
        if (ok) {
            memcpy(shown, s, sizeof *shown);
            model_publish(shown, inst->workspace);
            ok = memcmp(&shown->values, &s->values, sizeof s->values) == 0;
            free(shown);
        }
        if (!ok) snprintf(msg, sizeof msg, "outputs are not those of the model's state");
    }
    if (!ok) logf_(inst, ST_ERROR, "%s: corrupt FMU state (%s); refused, nothing changed", function, msg);
    return ok;
}

void saved_take(const Instance *inst, SavedState *saved) {
    saved_header(&saved->header);
    saved->mode = (uint32_t)inst->mode;
    saved->reserved = 0;
    memcpy(&saved->s, &inst->s, sizeof saved->s);
}

void saved_restore(Instance *inst, const SavedState *saved) {
    memcpy(&inst->s, &saved->s, sizeof inst->s);
    inst->mode = (Mode)saved->mode;
}

int saved_serialize(Instance *inst, const char *function, const SavedState *saved, void *bytes, size_t size) {
    if (!allowed(inst, function, GET_SET_MODES)) return ST_ERROR;
    if (!saved || !bytes) { logf_(inst, ST_ERROR, "%s: NULL argument", function); return ST_ERROR; }
    if (size != sizeof(SavedState)) {
        logf_(inst, ST_ERROR, "%s: size = %zu, the state takes %zu bytes", function, size, sizeof(SavedState));
        return ST_ERROR;
    }
    if (!saved_valid(inst, function, saved)) return ST_ERROR;
    memcpy(bytes, saved, sizeof(SavedState));
    return ST_OK;
}

int saved_deserialize(Instance *inst, const char *function, const void *bytes, size_t size, const void *out,
                      SavedState *probe) {
    if (!allowed(inst, function, GET_SET_MODES)) return ST_ERROR;
    if (!bytes || !out) { logf_(inst, ST_ERROR, "%s: NULL argument", function); return ST_ERROR; }
    if (size >= sizeof(ModelStateHeader)) { /* whose state is it? (names another FMU's) */
        memset(probe, 0, sizeof *probe);
        memcpy(&probe->header, bytes, sizeof probe->header);
        probe->mode = MODE_INSTANTIATED;
        if (!saved_valid(inst, function, probe)) return ST_ERROR;
    }
    if (size != sizeof(SavedState)) {
        logf_(inst, ST_ERROR, "%s: %zu bytes; a state of this %s build has %zu; refused", function, size,
              MODEL_IDENTIFIER_STR, sizeof(SavedState));
        return ST_ERROR;
    }
    memcpy(probe, bytes, sizeof *probe);
    return saved_check(inst, function, probe) ? ST_OK : ST_ERROR;
}
