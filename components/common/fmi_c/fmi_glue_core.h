/* Version-independent part of the FMI glue of the project's compiled FMUs: log
 * categories, formatted logging, the entry check, instance allocation and FMU state
 * copies.  Included by fmi2_glue_common.h and fmi3_glue_common.h, which define
 * glue_vlog for their FMI version.
 *
 * The including glue defines first:
 *   Snapshot      a plain struct, everything an FMU state restores (copied with memcpy);
 *   Instance      a struct with the members Snapshot s, phase, char *name, logging_on,
 *                 void *environment and void (*logger)(void) (the importer's logger,
 *                 cast by glue_vlog);
 *   PHASE_TERMINATED, PHASE_FAILED  the phases after fmiXTerminate and after a failure;
 *   GLUE_FAILED_FORMAT (optional)  the message of a call to a failed instance.
 * and defines, anywhere, the hook glue_state_restored declared below. */
#ifndef FMI_GLUE_CORE_H
#define FMI_GLUE_CORE_H

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* FMI 2.0 and 3.0 (and the models' ModelStatus) number OK 0 and Error 3. */
#define GLUE_OK 0
#define GLUE_WARNING 1
#define GLUE_DISCARD 2
#define GLUE_ERROR 3

/* After a model's doStep from t over h with `status`: the time advances on OK or Warning,
 * the last successful time stays at t on a Discard, an Error fails the instance (for glues
 * whose Instance has s.time and last_successful_time). */
#define GLUE_RECORD_STEP(inst, t, h, status)                                               \
    do {                                                                                   \
        if ((int)(status) <= GLUE_WARNING) {                                               \
            (inst)->s.time = (t) + (h);                                                    \
            (inst)->last_successful_time = (inst)->s.time;                                 \
        } else if ((int)(status) == GLUE_DISCARD) {                                        \
            (inst)->last_successful_time = (t);                                            \
        } else {                                                                           \
            (inst)->phase = PHASE_FAILED;                                                  \
        }                                                                                  \
    } while (0)

#ifndef GLUE_FAILED_FORMAT
#define GLUE_FAILED_FORMAT "%s: instance is in the error state"
#endif

/* Log category of a status (OK, Warning, Discard, Error). */
static const char *const category_of_status[] = {"logAll", "logStatusWarning", "logStatusDiscard",
                                                 "logStatusError"};

/* Formats a message and forwards it to the importer's logger; OK messages only when
 * logging is on.  Defined by the FMI-version header. */
static void glue_vlog(Instance *inst, int status, const char *format, va_list args)
    __attribute__((format(printf, 3, 0)));

/* Defines the printf-like logger `name(Instance *, status_type, format, ...)`. */
#define GLUE_LOGGER(name, status_type)                                                     \
    static void name(Instance *inst, status_type status, const char *format, ...) {       \
        va_list args;                                                                      \
        va_start(args, format);                                                            \
        glue_vlog(inst, (int)status, format, args);                                        \
        va_end(args);                                                                      \
    }

static void glue_log(Instance *inst, int status, const char *format, ...)
    __attribute__((format(printf, 3, 4)));
GLUE_LOGGER(glue_log, int)

/* Hook: called after an FMU state was copied into inst->s. */
static void glue_state_restored(Instance *inst);

/* Common entry check: 1 (refuse the call) without a usable instance or after a failure. */
static int unusable(Instance *inst, const char *function) {
    if (!inst) return 1;
    if (inst->phase == PHASE_FAILED) {
        glue_log(inst, GLUE_ERROR, GLUE_FAILED_FORMAT, function);
        return 1;
    }
    return 0;
}

/* A zeroed instance with its name and the importer's logger; NULL when out of memory. */
static inline Instance *glue_new_instance(const char *name, int logging_on, void *environment,
                                          void (*logger)(void)) {
    Instance *inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->name = strdup(name ? name : "");
    inst->logging_on = logging_on;
    inst->environment = environment;
    inst->logger = logger;
    return inst;
}

static void glue_free_instance(Instance *inst) {
    if (!inst) return;
    free(inst->name);
    free(inst);
}

/* Copies a Snapshot into *state, allocating it on first use; 0 when out of memory. */
static int glue_copy_to_state(void **state, const void *snapshot) {
    if (!*state) *state = malloc(sizeof(Snapshot));
    if (!*state) return 0;
    memcpy(*state, snapshot, sizeof(Snapshot));
    return 1;
}

#endif /* FMI_GLUE_CORE_H */
