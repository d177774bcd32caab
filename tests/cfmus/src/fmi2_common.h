/* FMI 2.0 Co-Simulation glue of the scalar models: instance life cycle, value access
 * through the model hooks and doStep; the functions every compiled FMU implements
 * alike come from components/common/fmi_c/fmi2_glue_common.h.  Included once, by
 * model_api.h. */
#ifndef FMI2_COMMON_H
#define FMI2_COMMON_H

#include <math.h>

#include "fmi2_glue_common.h"
#include "model_glue.h"

static double glue_last_successful_time(const Instance *inst) { return inst->last_successful_time; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *inst;
    (void)fmuResourceLocation; (void)visible;
    inst = glue_new_instance(instanceName, loggingOn, functions ? functions->componentEnvironment : NULL,
                             functions ? (void (*)(void))functions->logger : NULL);
    if (!inst) return NULL;
    if (fmuType != fmi2CoSimulation || !fmuGUID || strcmp(fmuGUID, MODEL_TOKEN) != 0) {
        model_log(inst, MODEL_ERROR, "fmi2Instantiate: %s", fmuType != fmi2CoSimulation
                  ? "only Co-Simulation is supported" : "GUID does not match the model description");
        glue_free_instance(inst);
        return NULL;
    }
    model_reset(&inst->s.data);
    inst->phase = PHASE_INSTANTIATED;
    return inst;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *inst = (Instance *)c;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (unusable(inst, "fmi2SetupExperiment")) return fmi2Error;
    inst->s.time = startTime;
    inst->last_successful_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (unusable(inst, "fmi2EnterInitializationMode")) return fmi2Error;
    inst->phase = PHASE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    ModelStatus status;
    if (unusable(inst, "fmi2ExitInitializationMode")) return fmi2Error;
    status = model_exit_initialization(inst);
    inst->phase = status >= MODEL_ERROR ? PHASE_FAILED : PHASE_STEPPING;
    return (fmi2Status)status;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!inst) return fmi2Error;
    memset(&inst->s, 0, sizeof inst->s);
    model_reset(&inst->s.data);
    inst->last_successful_time = 0.0;
    inst->phase = PHASE_INSTANTIATED;
    return fmi2OK;
}

/* Get/set loops: stop at the first bad reference and name it. */
#define ACCESS_LOOP(function, call)                                                        \
    Instance *inst = (Instance *)c;                                                      \
    size_t i;                                                                            \
    if (unusable(inst, function)) return fmi2Error;                                      \
    for (i = 0; i < nvr; i++) {                                                          \
        ModelStatus status = call;                                                       \
        if (status != MODEL_OK) {                                                        \
            if (status >= MODEL_ERROR)                                                   \
                model_log(inst, status, "%s: value reference %u failed", function, vr[i]); \
            return (fmi2Status)status;                                                   \
        }                                                                                \
    }                                                                                    \
    return fmi2OK;

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    ACCESS_LOOP("fmi2GetReal", model_get_real(inst, vr[i], &value[i]))
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    ACCESS_LOOP("fmi2SetReal", model_set_real(inst, vr[i], value[i]))
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    ACCESS_LOOP("fmi2GetInteger", model_get_integer(inst, vr[i], &value[i]))
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    ACCESS_LOOP("fmi2SetInteger", model_set_integer(inst, vr[i], value[i]))
}

/* No model has Boolean variables. */
FMI2_NO_GET(fmi2GetBoolean, fmi2Boolean)
FMI2_NO_SET(fmi2SetBoolean, fmi2Boolean)

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *inst = (Instance *)c;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (unusable(inst, "fmi2DoStep")) return fmi2Error;
    return (fmi2Status)checked_step(inst, "fmi2DoStep", currentCommunicationPoint, communicationStepSize);
}

#endif /* FMI2_COMMON_H */
