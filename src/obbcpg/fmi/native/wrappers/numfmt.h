/* Number formatting shared by the C numerics: a double written as Python's repr() writes it
 * (shortest digits that read back to the same double; "0.1", "1e-05", "inf", "nan", "2.0"),
 * so the one-line error messages of the native FMUs read like those of the Python flavour.
 * Header-only (static functions): nothing to add to a build. */
#ifndef OBBCPG_NUMFMT_H
#define OBBCPG_NUMFMT_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Size of a buffer that holds any formatted double (sign, 17 digits, point, exponent, NUL). */
#define NUMFMT_SIZE 32

/* Writes x into out (NUMFMT_SIZE bytes) as Python's repr(float) does; returns out. */
static const char *numfmt_repr(char *out, double x)
{
    char digits[NUMFMT_SIZE], buf[NUMFMT_SIZE];
    int prec, exponent = 0, n = 0, decpt, pos = 0, i;
    const char *p;

    if (isnan(x)) {
        strcpy(out, "nan");
        return out;
    }
    if (isinf(x)) {
        strcpy(out, x < 0 ? "-inf" : "inf");
        return out;
    }
    if (x == 0) {
        strcpy(out, signbit(x) ? "-0.0" : "0.0");
        return out;
    }
    /* the shortest precision whose correctly rounded digits read back to x */
    for (prec = 1; prec <= 17; prec++) {
        snprintf(buf, sizeof buf, "%.*e", prec - 1, x);
        if (strtod(buf, NULL) == x)
            break;
    }
    /* buf = [-]d[.ddd]e[+-]XX: collect the digits and the exponent */
    for (p = buf; *p && *p != 'e'; p++)
        if (*p >= '0' && *p <= '9')
            digits[n++] = *p;
    if (*p == 'e')
        exponent = atoi(p + 1);
    while (n > 1 && digits[n - 1] == '0')
        n--;
    digits[n] = '\0';
    decpt = exponent + 1; /* x = 0.d1d2... * 10^decpt */
    if (x < 0)
        out[pos++] = '-';
    if (decpt > -4 && decpt <= 16) {
        if (decpt <= 0) {
            out[pos++] = '0';
            out[pos++] = '.';
            for (i = 0; i < -decpt; i++)
                out[pos++] = '0';
            for (i = 0; i < n; i++)
                out[pos++] = digits[i];
        } else if (decpt >= n) {
            for (i = 0; i < n; i++)
                out[pos++] = digits[i];
            for (i = n; i < decpt; i++)
                out[pos++] = '0';
            out[pos++] = '.';
            out[pos++] = '0';
        } else {
            for (i = 0; i < n; i++) {
                if (i == decpt)
                    out[pos++] = '.';
                out[pos++] = digits[i];
            }
        }
        out[pos] = '\0';
    } else {
        out[pos++] = digits[0];
        if (n > 1) {
            out[pos++] = '.';
            for (i = 1; i < n; i++)
                out[pos++] = digits[i];
        }
        snprintf(out + pos, NUMFMT_SIZE - pos, "e%c%02d", decpt - 1 < 0 ? '-' : '+', abs(decpt - 1));
    }
    return out;
}

#endif
