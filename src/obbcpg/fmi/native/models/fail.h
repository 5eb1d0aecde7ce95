/* A refusal of the model maths (cpg_core.c, legs_core.c, mujoco_body.c): one line into the
 * caller's message buffer. Header-only (a static function): nothing to add to a build. */
#ifndef OBBCPG_FAIL_H
#define OBBCPG_FAIL_H

#include <stdarg.h>
#include <stdio.h>

/* printf `format` into msg[size] when msg is given; returns -1. */
static int fail(char *msg, size_t size, const char *format, ...)
{
    va_list args;
    if (msg && size) {
        va_start(args, format);
        vsnprintf(msg, size, format, args);
        va_end(args);
    }
    return -1;
}
#endif
