/* Instance data shared by the FMI 2.0 and 3.0 glue of the supplier actuator. */
#ifndef INSTANCE_H
#define INSTANCE_H

#include <stdlib.h>
#include <string.h>

#include "linear_actuator.h"
#include "model_vars.h" /* generated: MODEL_TOKEN, VR_<name>, variable access switches */

enum { PHASE_INSTANTIATED, PHASE_INITIALIZATION, PHASE_EVENT, PHASE_CONTINUOUS, PHASE_STEPPING,
       PHASE_TERMINATED, PHASE_FAILED };

/* Everything an FMU state restores. */
/* What the shared FMI glue (components/common/fmi_c) logs for a call to a failed instance. */
#define GLUE_FAILED_FORMAT "%s: the instance has failed before"

typedef struct {
    Actuator a;
    double time; /* s */
} Snapshot;

typedef struct {
    Snapshot s;
    int phase;
    int model_exchange;
    int dirty; /* inputs, states or time changed since the outputs were computed */
    char *name;
    int logging_on;
    void *environment;
    void (*logger)(void);
} Instance;

static int before_end_of_initialization(const Instance *inst) {
    return inst->phase == PHASE_INSTANTIATED || inst->phase == PHASE_INITIALIZATION;
}

/* Bring outputs (and, in Model Exchange, derivatives) up to date. */
static void refresh(Instance *inst) {
    if (!inst->dirty) return;
    if (before_end_of_initialization(inst)) act_settle(&inst->s.a);
    else if (inst->model_exchange) act_continuous(&inst->s.a);
    inst->dirty = 0;
}

/* Hook of the shared FMI glue: outputs are recomputed after a restored state. */
static void glue_state_restored(Instance *inst) { inst->dirty = 1; }

/* Can variable `vr` of `causality` be set now? */
static int settable(const Instance *inst, int causality) {
    if (causality == CAUSALITY_INPUT) return 1;
    return causality == CAUSALITY_PARAMETER && before_end_of_initialization(inst);
}

#endif
