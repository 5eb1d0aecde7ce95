/* harness.h -- what the hostile harness (harness.c) needs of one FMI version: every call it
 * makes, as one table of function pointers over the FMI 2 or FMI 3 API (api2.c, api3.c),
 * statuses numbered as both number them (OK 0 .. Fatal 4). */
#ifndef HARNESS_H
#define HARNESS_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    int version;
    /* instantiate with a logger counting messages; NULL if refused */
    void *(*instantiate)(const char *name, const char *token);
    void (*free_instance)(void *c);
    int (*enter_initialization)(void *c, double start); /* FMI 2: setupExperiment first */
    int (*exit_initialization)(void *c);
    int (*do_step)(void *c, double t, double h);
    int (*terminate)(void *c);
    int (*reset)(void *c);
    int (*get_real)(void *c, const uint32_t vr[], size_t n, double v[]);
    int (*set_real)(void *c, const uint32_t vr[], size_t n, const double v[]);
    int (*get_integer)(void *c, const uint32_t vr[], size_t n, int32_t v[]);
    int (*set_integer)(void *c, const uint32_t vr[], size_t n, const int32_t v[]);
    int (*get_boolean)(void *c, const uint32_t vr[], size_t n, int v[]); /* 0 or 1 as given back */
    int (*set_boolean)(void *c, const uint32_t vr[], size_t n, const int v[]);
    int (*get_string)(void *c, const uint32_t vr[], size_t n, const char *v[]);
    int (*set_string)(void *c, const uint32_t vr[], size_t n, const char *const v[]);
    int (*get_state)(void *c, void **state);
    int (*set_state)(void *c, void *state);
    int (*free_state)(void *c, void **state);
    int (*state_size)(void *c, void *state, size_t *size);
    int (*serialize)(void *c, void *state, unsigned char *bytes, size_t size);
    int (*deserialize)(void *c, const unsigned char *bytes, size_t size, void **state);
    int (*time)(void *c, double *t); /* the instance's time: lastSuccessfulTime / the time variable */
    int n_functions;                 /* every function of the version's API, each called by call(): */
    int (*call)(void *c, int function, int variant); /* function 0 .. n_functions - 1, variant 0 or 1 */
    const char *(*function_name)(int function);
} Api;

extern const Api API2, API3;
extern long logged; /* messages the logger received */

#endif
