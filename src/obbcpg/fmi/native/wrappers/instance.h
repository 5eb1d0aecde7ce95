/* instance.h -- what fmi2.c and fmi3.c share (defined in instance.c): one instance of a
 * model, its FMI mode, value access by vr with type and causality checks, logging, and FMU
 * state copies. Knows no FMI type. Statuses use the numbering FMI 2 and FMI 3 have in
 * common (OK 0, Warning 1, Discard 2, Error 3, Fatal 4). */
#ifndef OBBCPG_INSTANCE_H
#define OBBCPG_INSTANCE_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

enum { ST_OK = 0, ST_WARNING = 1, ST_DISCARD = 2, ST_ERROR = 3, ST_FATAL = 4 };

typedef enum {
    MODE_INSTANTIATED = 1 << 0,
    MODE_INITIALIZATION = 1 << 1,
    MODE_STEP = 1 << 2,
    MODE_TERMINATED = 1 << 3,
    MODE_ERROR = 1 << 4 /* after an Error: only get, reset, terminate and free remain */
} Mode;

struct Instance;
typedef void (*LogFunction)(struct Instance *instance, int status, const char *category, const char *message);

typedef struct Instance {
    char *name;                  /* instance name, owned */
    LogFunction log;             /* the wrapper's: calls the importer's logger */
    void *callbacks;             /* owned copy of the wrapper's callback data (FMI 2: the importer's
                                    fmi2CallbackFunctions, copied at instantiation), or NULL */
    void *environment;           /* componentEnvironment / instanceEnvironment */
    void *logger;                /* the importer's logger function pointer */
    bool logging;                /* debug logging on: also OK-status messages */
    bool time_variable;          /* FMI 3: vr N_VARIABLES is the independent variable time, read only */
    Mode mode;
    ModelWorkspace *workspace;   /* the model's scratch memory outside s (model.h), owned; or NULL */
    ModelState s;
} Instance;

/* An FMU state: a tagged copy. Its serialisation is exactly these bytes. */
typedef struct {
    ModelStateHeader header;
    uint32_t mode;
    uint32_t reserved;
    ModelState s;
} SavedState;

#define GET_SET_MODES (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP | MODE_TERMINATED | MODE_ERROR)
#define SET_MODES (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP)

/* "Real", "Integer", "Boolean" or "String". */
const char *type_name(ModelType type);

/* One line to the importer's logger: "<Model> '<instance>': <text>". Errors and discards
 * are always passed on (the importer decides what to show); other messages only with
 * debug logging on. */
void logf_(Instance *inst, int status, const char *format, ...);

/* Is the call allowed in the current mode (a set of Mode bits)? Logs and returns false when not. */
bool allowed(Instance *inst, const char *function, unsigned modes);

/* A new instance; callbacks[callbacks_size] (may be NULL) is copied, nothing of the
 * importer's is kept by pointer but the logger and the environment FMI keeps valid.
 * NULL when out of memory or the model's workspace cannot be made (logged). */
Instance *instance_new(const char *name, LogFunction log, void *logger, void *environment,
                       const void *callbacks, size_t callbacks_size, bool logging);

/* Frees an instance and all it owns (also one half made by instance_new). */
void instance_free(Instance *inst);

/* Back to Instantiated with the start values, as fmiReset asks. */
void instance_reset(Instance *inst);

/* Checks every vr of a get (set false) or set of `type` before touching any value: a
 * refused get or set changes nothing. ST_OK or ST_ERROR, logged. */
int check_access(Instance *inst, const char *function, const uint32_t vr[], size_t n, const void *values,
                 ModelType type, bool set);

/* Sets String vr (checked by check_access) to a copy of value; ST_OK or ST_ERROR, logged. */
int set_string(Instance *inst, const char *function, uint32_t vr, const char *value);

/* ExitInitializationMode: starts the model (Step Mode), or Error mode with the model's message. */
int instance_exit_initialization(Instance *inst, const char *function);

/* DoStep from t over h (s): ST_OK, ST_DISCARD with the state kept, or ST_ERROR; logged. */
int instance_do_step(Instance *inst, const char *function, double t, double h);

/* Is `saved` a state of this model (same identifier, build token and size, a mode)? Logs why not. */
bool saved_valid(Instance *inst, const char *function, const SavedState *saved);

/* The whole of a state checked before it is restored: header, mode, times, every value
 * in its type's range, a model not started all zero bytes, a started one
 * model_check_state's and its outputs model_publish's. Logs why not. */
bool saved_check(Instance *inst, const char *function, const SavedState *saved);

/* The instance's state into / from an FMU state copy. */
void saved_take(const Instance *inst, SavedState *saved);
void saved_restore(Instance *inst, const SavedState *saved);

/* Serialisation of `saved` into bytes[size] (size must be sizeof(SavedState)); ST_OK or ST_ERROR, logged. */
int saved_serialize(Instance *inst, const char *function, const SavedState *saved, void *bytes, size_t size);

/* A serialised state bytes[size] read into *probe once it is one of this build's (another
 * FMU's is named); `out` is the caller's FMUstate pointer (must not be NULL). ST_OK or ST_ERROR. */
int saved_deserialize(Instance *inst, const char *function, const void *bytes, size_t size, const void *out,
                      SavedState *probe);

#endif
