/* Version-independent part of the scalar models' glue: the models' logger, the FMU
 * state hook of the shared FMI glue and doStep's handling of the step's status.
 * Included by fmi2_common.h / fmi3_common.h, after the shared FMI glue. */
#ifndef MODEL_GLUE_H
#define MODEL_GLUE_H

GLUE_LOGGER(model_log, ModelStatus)

/* A restored state resumes at its own time. */
static void glue_state_restored(Instance *inst) { inst->last_successful_time = inst->s.time; }

/* doStep from t by h: time advances on success, a discarded step keeps t as the last
 * successful time, an error fails the instance. */
static ModelStatus checked_step(Instance *inst, const char *function, double t, double h) {
    ModelStatus status;
    if (inst->phase != PHASE_STEPPING || !(h >= 0.0)) {
        model_log(inst, MODEL_ERROR, "%s: not in step mode or negative step size", function);
        return MODEL_ERROR;
    }
    status = model_do_step(inst, t, h);
    GLUE_RECORD_STEP(inst, t, h, status);
    return status;
}

#endif /* MODEL_GLUE_H */
