/* Version-independent part of the table-driven glue: value access through VARS[],
 * lazy model updates and event updates; logging and the entry check come from
 * components/common/fmi_c/fmi_glue_core.h.  Included once, by table_api.h. */
#ifndef TABLE_CORE_H
#define TABLE_CORE_H

#include <math.h>

#include "fmi_glue_core.h"

#define N_VARS (sizeof VARS / sizeof VARS[0])

GLUE_LOGGER(model_log, ModelStatus)

static const VarInfo *find_var(unsigned vr) {
    size_t i;
    for (i = 0; i < N_VARS; i++)
        if (VARS[i].vr == vr) return &VARS[i];
    return NULL;
}

static void ensure_updated(Instance *inst) {
    if (inst->dirty) {
        model_update(inst);
        inst->dirty = 0;
    }
}

/* A restored state resumes at its own time; outputs are recomputed on demand. */
static void glue_state_restored(Instance *inst) {
    inst->last_successful_time = inst->s.time;
    inst->dirty = 1;
}

static int before_end_of_initialization(const Instance *inst) {
    return inst->phase == PHASE_INSTANTIATED || inst->phase == PHASE_INITIALIZATION;
}

/* Copy the values of nvr variables of one type into `values` (nValues elements in all). */
static ModelStatus core_get(Instance *inst, const char *function, const unsigned vrs[], size_t nvr,
                            VarType type, void *values, size_t nValues) {
    size_t i, k = 0;
    char *out = (char *)values;
    ensure_updated(inst);
    for (i = 0; i < nvr; i++) {
        const VarInfo *v;
#if FMI_VERSION == 3
        if (vrs[i] == 0 && type == T_FLOAT64) { /* the independent variable */
            if (k + 1 > nValues) break;
            memcpy(out + k * sizeof(double), &inst->s.time, sizeof(double));
            k += 1;
            continue;
        }
#endif
        v = find_var(vrs[i]);
        if (!v || v->type != type) {
            model_log(inst, MODEL_ERROR, "%s: value reference %u is %s", function, vrs[i],
                      v ? "of another type" : "unknown");
            return MODEL_ERROR;
        }
        if (k + v->count > nValues) break;
        memcpy(out + k * v->size, (const char *)&inst->s.data + v->offset, v->count * v->size);
        k += v->count;
    }
    if (i < nvr || k != nValues) {
        model_log(inst, MODEL_ERROR, "%s: nValues (%zu) does not match the variables' sizes", function, nValues);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

/* Set nvr variables of one type from `values`; refuses what cannot be set in this phase. */
static ModelStatus core_set(Instance *inst, const char *function, const unsigned vrs[], size_t nvr,
                            VarType type, const void *values, size_t nValues) {
    size_t i, k = 0;
    const char *in = (const char *)values;
    for (i = 0; i < nvr; i++) {
        const VarInfo *v = find_var(vrs[i]);
        if (!v || v->type != type) {
            model_log(inst, MODEL_ERROR, "%s: value reference %u is %s", function, vrs[i],
                      v ? "of another type" : "unknown or the independent variable");
            return MODEL_ERROR;
        }
        if (!before_end_of_initialization(inst) &&
            !(v->causality == CAUS_INPUT || (v->causality == CAUS_PARAMETER && !v->fixed))) {
            model_log(inst, MODEL_ERROR, "%s: value reference %u cannot be set after initialization",
                      function, vrs[i]);
            return MODEL_ERROR;
        }
        if (k + v->count > nValues) break;
        memcpy((char *)&inst->s.data + v->offset, in + k * v->size, v->count * v->size);
        k += v->count;
    }
    if (i < nvr || k != nValues) {
        model_log(inst, MODEL_ERROR, "%s: nValues (%zu) does not match the variables' sizes", function, nValues);
        return MODEL_ERROR;
    }
    inst->dirty = 1;
    return MODEL_OK;
}

/* One event update; the result starts from the pending time event. */
static void core_event_update(Instance *inst, EventResult *result) {
    int initial = inst->initial_event;
    inst->initial_event = 0;
    ensure_updated(inst);
    memset(result, 0, sizeof *result);
    result->next_time_defined = inst->s.next_time_defined;
    result->next_time = inst->s.next_time;
    model_event_update(inst, initial, result);
    inst->s.next_time_defined = result->next_time_defined;
    inst->s.next_time = result->next_time;
    inst->dirty = 1;
}

static Instance *core_instantiate(const char *name, const char *token, int loggingOn, void *environment,
                                  void (*logger)(void), int model_exchange) {
    Instance *inst = glue_new_instance(name, loggingOn, environment, logger);
    if (!inst) return NULL;
    inst->model_exchange = model_exchange;
    if (!token || strcmp(token, MODEL_TOKEN) != 0 || (model_exchange ? !HAS_ME : !HAS_CS)) {
        model_log(inst, MODEL_ERROR, "instantiate: %s",
                  (!token || strcmp(token, MODEL_TOKEN) != 0) ? "token does not match the model description"
                  : model_exchange ? "Model Exchange is not supported" : "Co-Simulation is not supported");
        glue_free_instance(inst);
        return NULL;
    }
    table_reset(&inst->s.data);
    inst->dirty = 1;
    inst->phase = PHASE_INSTANTIATED;
    return inst;
}

static ModelStatus core_exit_initialization(Instance *inst) {
    ModelStatus status = model_exit_initialization(inst);
    inst->dirty = 1;
    if (status >= MODEL_ERROR) inst->phase = PHASE_FAILED;
    else inst->phase = inst->model_exchange ? PHASE_EVENT : PHASE_STEPPING;
    inst->initial_event = inst->model_exchange;
    return status;
}

static ModelStatus core_require(Instance *inst, Phase phase, const char *function) {
    if (inst->phase != phase) {
        model_log(inst, MODEL_ERROR, "%s: not allowed in the current mode", function);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

static ModelStatus core_do_step(Instance *inst, const char *function, double t, double h, StepResult *result) {
    ModelStatus status;
    memset(result, 0, sizeof *result);
    if (inst->phase != PHASE_STEPPING || !(h >= 0.0)) {
        model_log(inst, MODEL_ERROR, "%s: not in Step Mode or negative step size", function);
        return MODEL_ERROR;
    }
    ensure_updated(inst);
    status = model_do_step(inst, t, h, result);
    GLUE_RECORD_STEP(inst, t, h, status);
    inst->dirty = 1;
    return status;
}

#endif /* TABLE_CORE_H */
