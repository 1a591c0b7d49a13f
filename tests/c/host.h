/* What both C test hosts share: a printf-style FMI logger for warnings and errors, and a
 * check that stops the program on a failing call. */
#ifndef HOST_H
#define HOST_H
#include <stdarg.h>
#include <stdio.h>

#include "fmi2FunctionTypes.h"

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list args;
    (void)env;
    if (status < fmi2Warning) return;
    va_start(args, message);
    fprintf(stderr, "[%s %s] ", instance, category);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

/* An FMI call returning worse than fmi2Warning ends the program. */
#define CHECK(call)                                                   \
    do {                                                              \
        int s_ = (int)(call);                                         \
        if (s_ > (int)fmi2Warning) {                                  \
            fprintf(stderr, "%s failed with %d\n", #call, s_);        \
            return 1;                                                 \
        }                                                             \
    } while (0)

/* A native API call returning anything but 0 (CRANE_CONTROLLER_OK) ends the program. */
#define CHECK_OK(call)                                                \
    do {                                                              \
        int s_ = (int)(call);                                         \
        if (s_ != 0) {                                                \
            fprintf(stderr, "%s failed with %d\n", #call, s_);        \
            return 1;                                                 \
        }                                                             \
    } while (0)

#endif
