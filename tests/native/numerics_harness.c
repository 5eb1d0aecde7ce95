/* A command-line driver of the C numerics (cpg_core, legs_core) for tests/native/test_c_numerics.py.
 *
 * Reads commands from stdin, one per line, whitespace-separated, and answers each with one
 * line on stdout (doubles as %.17g, so they read back exactly; refusals as "error <message>"):
 *
 *   names N0 N1 ...                    neuron names for messages (default n0, n1, ...)
 *   topology N E a0 b0 a1 b1 ...       the network
 *   init r0 .. rN-1 Ma0 Mb0 Ma1 ...    cpg_init                       -> ok v=<bits>
 *   step r0 .. rN-1 | step -           cpg_step with / without new r  -> v=<bits>
 *   run U                              U updates, r unchanged         -> the U bit strings
 *   state                              k, r, v, M of the network
 *   dostep start period t h r0 .. | -  cpg_do_step                    -> <updates done> v=<bits>
 *   due start period t h               cpg_updates_due                -> count
 *   last elapsed period                cpg_last_update_within
 *   params ra rb                       cpg_edge_params                -> r' f theta_a theta_b w_ab w_ba
 *   checkstart r0 .. p/q p/q ... WHAT  cpg_check_start, WHAT the rest of the line
 *                                      -> ok transient period fired... | error ... (transient period never)
 *   period X                           cpg_check_update_period
 *   legs_init p0 .. p16 start_time     legs_init                      -> ok
 *   legs_step t h c0 .. c11            legs_step                      -> the 15 outputs
 *   legs_drive hold h U                U rows of 12 commands follow (one line each): each held
 *                                      `hold` s in steps of h from the model time; prints the
 *                                      15 outputs after every step
 *   legs_state                         steps, x, stance, command_on, body_position
 *   legs_discretise                    phi (16) and gamma (12) of the current parameters
 *   legs_param i value                 legs_check_parameter
 *   legs_margin a0 .. a5 s0 .. s5      legs_stability_margin of the current parameters at
 *                                      angles a, stance s (0/1)      -> the margin
 *   expm n a00 a01 ...                 legs_expm
 *   repr x                             numfmt_repr
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cpg_core.h"
#include "legs_core.h"
#include "numfmt.h"

static CpgTopology topology;
static char names[CPG_MAX_NEURONS][64];
static CpgState cpg;
static LegState legs;
static char line[1 << 16];

static char *next_token(void) { return strtok(NULL, " \t\r\n"); }

static double number(void)
{
    char *token = next_token();
    if (!token) {
        fprintf(stderr, "missing number\n");
        exit(2);
    }
    return strtod(token, NULL);
}

static long long integer(void)
{
    char *token = next_token();
    if (!token) {
        fprintf(stderr, "missing integer\n");
        exit(2);
    }
    return strtoll(token, NULL, 10);
}

static void print_bits(const unsigned char *v, int n)
{
    int i;
    for (i = 0; i < n; i++)
        putchar(v[i] ? '1' : '0');
}

/* r0 .. rN-1, or "-" for none; returns r or NULL */
static const long long *read_r(long long *r)
{
    char *token = next_token();
    int n;
    if (!token || strcmp(token, "-") == 0)
        return NULL;
    r[0] = strtoll(token, NULL, 10);
    for (n = 1; n < topology.n_neurons; n++)
        r[n] = integer();
    return r;
}

static void print_outputs(void)
{
    double out[LEGS_N_OUTPUTS];
    int i;
    legs_outputs(&legs, out);
    for (i = 0; i < LEGS_N_OUTPUTS; i++)
        printf(i ? " %.17g" : "%.17g", out[i]);
    putchar('\n');
}

int main(void)
{
    char msg[CPG_MESSAGE_SIZE];
    long long r[CPG_MAX_NEURONS];
    int i, j;
    for (i = 0; i < CPG_MAX_NEURONS; i++) {
        snprintf(names[i], sizeof names[i], "n%d", i);
        topology.neurons[i] = names[i];
    }
    while (fgets(line, sizeof line, stdin)) {
        char *command = strtok(line, " \t\r\n");
        msg[0] = '\0';
        if (!command)
            continue;
        if (strcmp(command, "names") == 0) {
            char *token;
            for (i = 0; i < CPG_MAX_NEURONS && (token = next_token()); i++)
                snprintf(names[i], sizeof names[i], "%s", token);
            puts("ok");
        } else if (strcmp(command, "topology") == 0) {
            topology.n_neurons = (int)integer();
            topology.n_edges = (int)integer();
            for (i = 0; i < topology.n_edges && i < CPG_MAX_EDGES; i++) {
                topology.edges[i][0] = (int)integer();
                topology.edges[i][1] = (int)integer();
            }
            puts("ok");
        } else if (strcmp(command, "init") == 0) {
            double M[CPG_MAX_EDGES][2];
            for (i = 0; i < topology.n_neurons; i++)
                r[i] = integer();
            for (i = 0; i < topology.n_edges; i++) {
                M[i][0] = number();
                M[i][1] = number();
            }
            if (cpg_init(&cpg, &topology, r, (const double(*)[2])M, msg, sizeof msg))
                printf("error %s\n", msg);
            else {
                printf("ok v=");
                print_bits(cpg.v, topology.n_neurons);
                putchar('\n');
            }
        } else if (strcmp(command, "step") == 0) {
            const long long *given = read_r(r);
            if (cpg_step(&cpg, &topology, given, msg, sizeof msg))
                printf("error %s\n", msg);
            else {
                printf("v=");
                print_bits(cpg.v, topology.n_neurons);
                putchar('\n');
            }
        } else if (strcmp(command, "run") == 0) {
            long long updates = integer(), k;
            for (k = 0; k < updates; k++) {
                cpg_step(&cpg, &topology, NULL, NULL, 0);
                print_bits(cpg.v, topology.n_neurons);
                putchar(k + 1 < updates ? ' ' : '\n');
            }
            if (!updates)
                putchar('\n');
        } else if (strcmp(command, "state") == 0) {
            printf("k=%lld r=", cpg.k);
            for (i = 0; i < topology.n_neurons; i++)
                printf(i ? ",%lld" : "%lld", cpg.r[i]);
            printf(" v=");
            print_bits(cpg.v, topology.n_neurons);
            printf(" M=");
            for (i = 0; i < topology.n_edges; i++)
                printf(i ? ",%.17g,%.17g" : "%.17g,%.17g", cpg.M[i][0], cpg.M[i][1]);
            putchar('\n');
        } else if (strcmp(command, "dostep") == 0) {
            double start = number(), period = number(), t = number(), h = number();
            const long long *given = read_r(r);
            long long done = cpg_do_step(&cpg, &topology, start, period, t, h, given, msg, sizeof msg);
            if (done < 0)
                printf("error %s\n", msg);
            else {
                printf("%lld v=", done);
                print_bits(cpg.v, topology.n_neurons);
                putchar('\n');
            }
        } else if (strcmp(command, "due") == 0) {
            double start = number(), period = number(), t = number(), h = number();
            long long due = cpg_updates_due(&cpg, start, period, t, h, msg, sizeof msg);
            if (due < 0)
                printf("error %s\n", msg);
            else
                printf("%lld\n", due);
        } else if (strcmp(command, "last") == 0) {
            double elapsed = number(), period = number();
            printf("%lld\n", cpg_last_update_within(elapsed, period));
        } else if (strcmp(command, "params") == 0) {
            CpgEdgeParams p;
            long long ra = integer(), rb = integer();
            if (cpg_edge_params(ra, rb, &p, msg, sizeof msg))
                printf("error %s\n", msg);
            else
                printf("%lld %lld %.17g %.17g %.17g %.17g\n", p.r_prime, p.f, p.theta_a, p.theta_b, p.w_ab, p.w_ba);
        } else if (strcmp(command, "checkstart") == 0) {
            CpgFraction M0[CPG_MAX_EDGES][2];
            CpgOrbit orbit;
            char *what;
            memset(&orbit, 0, sizeof orbit);
            orbit.never_fires = -2;
            for (i = 0; i < topology.n_neurons; i++)
                r[i] = integer();
            for (i = 0; i < topology.n_edges; i++)
                for (j = 0; j < 2; j++) {
                    char *token = next_token(), *slash = token ? strchr(token, '/') : NULL;
                    M0[i][j].num = token ? strtoll(token, NULL, 10) : 0;
                    M0[i][j].den = slash ? strtoll(slash + 1, NULL, 10) : 1;
                }
            what = strtok(NULL, "\r\n");
            if (!what)
                what = "start state";
            while (*what == ' ')
                what++;
            if (cpg_check_start(&topology, r, (const CpgFraction(*)[2])M0, what, &orbit, msg, sizeof msg))
                printf("error %s (%lld %lld %d)\n", msg, orbit.transient, orbit.period, orbit.never_fires);
            else {
                printf("ok %lld %lld", orbit.transient, orbit.period);
                for (i = 0; i < topology.n_neurons; i++)
                    printf(" %lld", orbit.fired[i]);
                putchar('\n');
            }
        } else if (strcmp(command, "period") == 0) {
            double period = number();
            if (cpg_check_update_period(NULL, period, msg, sizeof msg))
                printf("error %s\n", msg);
            else
                puts("ok");
        } else if (strcmp(command, "legs_init") == 0) {
            double values[LEGS_N_PARAMS], start;
            LegParams p;
            for (i = 0; i < LEGS_N_PARAMS; i++)
                values[i] = number();
            start = number();
            legs_params_from_array(&p, values);
            if (legs_init(&legs, &p, start, msg, sizeof msg))
                printf("error %s\n", msg);
            else
                puts("ok");
        } else if (strcmp(command, "legs_step") == 0) {
            double t = number(), h = number(), u[LEGS_N_COMMANDS];
            for (i = 0; i < LEGS_N_COMMANDS; i++)
                u[i] = number();
            if (legs_step(&legs, t, h, u, NULL, msg, sizeof msg))
                printf("error %s\n", msg);
            else
                print_outputs();
        } else if (strcmp(command, "legs_drive") == 0) {
            double hold = number(), h = number(), t0 = legs_time(&legs), u[LEGS_N_COMMANDS];
            long long rows = integer(), k, per_hold = (long long)(hold / h + 0.5), step;
            for (k = 0; k < rows; k++) {
                if (!fgets(line, sizeof line, stdin)) {
                    fprintf(stderr, "legs_drive: missing command rows\n");
                    return 2;
                }
                u[0] = strtod(strtok(line, " \t\r\n"), NULL);
                for (i = 1; i < LEGS_N_COMMANDS; i++)
                    u[i] = number();
                for (step = 0; step < per_hold; step++) {
                    double t = t0 + (double)(k * per_hold + step) * h;
                    if (legs_step(&legs, t, h, u, NULL, msg, sizeof msg)) {
                        printf("error %s\n", msg);
                        return 1;
                    }
                    print_outputs();
                }
            }
        } else if (strcmp(command, "legs_state") == 0) {
            printf("%lld", legs.steps);
            for (i = 0; i < 4; i++)
                for (j = 0; j < LEGS_N; j++)
                    printf(" %.17g", legs.x[i][j]);
            for (j = 0; j < LEGS_N; j++)
                printf(" %d", legs.stance[j]);
            for (i = 0; i < 2; i++)
                for (j = 0; j < LEGS_N; j++)
                    printf(" %d", legs.command_on[i][j]);
            printf(" %.17g\n", legs.body_position);
        } else if (strcmp(command, "legs_discretise") == 0) {
            for (i = 0; i < 4; i++)
                for (j = 0; j < 4; j++)
                    printf(i || j ? " %.17g" : "%.17g", legs.phi[i][j]);
            for (i = 0; i < 4; i++)
                for (j = 0; j < 3; j++)
                    printf(" %.17g", legs.gamma[i][j]);
            putchar('\n');
        } else if (strcmp(command, "legs_margin") == 0) {
            double angle[LEGS_N];
            unsigned char stance[LEGS_N];
            for (i = 0; i < LEGS_N; i++)
                angle[i] = number();
            for (i = 0; i < LEGS_N; i++)
                stance[i] = integer() != 0;
            printf("%.17g\n", legs_stability_margin(&legs.params, angle, stance));
        } else if (strcmp(command, "legs_param") == 0) {
            int index = (int)integer();
            double value = number();
            if (legs_check_parameter(index, value, msg, sizeof msg))
                printf("error %s\n", msg);
            else
                puts("ok");
        } else if (strcmp(command, "expm") == 0) {
            int n = (int)integer();
            double a[49], out[49];
            for (i = 0; i < n * n; i++)
                a[i] = number();
            legs_expm(n, a, out);
            for (i = 0; i < n * n; i++)
                printf(i ? " %.17g" : "%.17g", out[i]);
            putchar('\n');
        } else if (strcmp(command, "repr") == 0) {
            char text[NUMFMT_SIZE];
            puts(numfmt_repr(text, number()));
        } else {
            fprintf(stderr, "unknown command %s\n", command);
            return 2;
        }
        fflush(stdout);
    }
    return 0;
}
