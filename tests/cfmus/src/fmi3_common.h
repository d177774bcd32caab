/* FMI 3.0 Co-Simulation glue of the scalar models (see fmi2_common.h for the FMI 2.0
 * twin); the functions every compiled FMU implements alike come from
 * components/common/fmi_c/fmi3_glue_common.h, the refused Model Exchange and Event
 * Mode functions from fmi3_co_simulation_only.h.  Value reference 0 is the
 * independent variable `time`; model variables start at 1. */
#ifndef FMI3_COMMON_H
#define FMI3_COMMON_H

#include <math.h>

#include "fmi3_glue_common.h"
#include "fmi3_co_simulation_only.h"
#include "model_glue.h"

#define VR_TIME 0u

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                               "Model Exchange is not supported");
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance *inst;
    (void)resourcePath; (void)visible; (void)eventModeUsed; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    inst = glue_new_instance(instanceName, loggingOn, instanceEnvironment, (void (*)(void))logMessage);
    if (!inst) return NULL;
    if (!instantiationToken || strcmp(instantiationToken, MODEL_TOKEN) != 0) {
        model_log(inst, MODEL_ERROR,
                  "fmi3InstantiateCoSimulation: instantiation token does not match the model description");
        glue_free_instance(inst);
        return NULL;
    }
    model_reset(&inst->s.data);
    inst->phase = PHASE_INSTANTIATED;
    return inst;
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Instance *inst = (Instance *)instance;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (unusable(inst, "fmi3EnterInitializationMode")) return fmi3Error;
    inst->s.time = startTime;
    inst->last_successful_time = startTime;
    inst->phase = PHASE_INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    ModelStatus status;
    if (unusable(inst, "fmi3ExitInitializationMode")) return fmi3Error;
    status = model_exit_initialization(inst);
    inst->phase = status >= MODEL_ERROR ? PHASE_FAILED : PHASE_STEPPING;
    return (fmi3Status)status;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (!inst) return fmi3Error;
    memset(&inst->s, 0, sizeof inst->s);
    model_reset(&inst->s.data);
    inst->last_successful_time = 0.0;
    inst->phase = PHASE_INSTANTIATED;
    return fmi3OK;
}

/* Scalar variables only: nValues must equal nValueReferences. */
#define ACCESS_LOOP(function, call)                                                        \
    Instance *inst = (Instance *)instance;                                               \
    size_t i;                                                                            \
    if (unusable(inst, function)) return fmi3Error;                                      \
    if (nValues != nValueReferences) {                                                   \
        model_log(inst, MODEL_ERROR, "%s: nValues (%zu) != nValueReferences (%zu)",      \
                  function, nValues, nValueReferences);                                  \
        return fmi3Error;                                                                \
    }                                                                                    \
    for (i = 0; i < nValueReferences; i++) {                                             \
        ModelStatus status = call;                                                       \
        if (status != MODEL_OK) {                                                        \
            if (status >= MODEL_ERROR)                                                   \
                model_log(inst, status, "%s: value reference %u failed", function,       \
                          valueReferences[i]);                                           \
            return (fmi3Status)status;                                                   \
        }                                                                                \
    }                                                                                    \
    return fmi3OK;

static ModelStatus get_float64(Instance *inst, unsigned vr, double *value) {
    if (vr == VR_TIME) {
        *value = inst->s.time;
        return MODEL_OK;
    }
    return model_get_real(inst, vr, value);
}

static ModelStatus set_float64(Instance *inst, unsigned vr, double value) {
    return vr == VR_TIME ? MODEL_ERROR : model_set_real(inst, vr, value);
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    ACCESS_LOOP("fmi3GetFloat64", get_float64(inst, valueReferences[i], &values[i]))
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues) {
    ACCESS_LOOP("fmi3SetFloat64", set_float64(inst, valueReferences[i], values[i]))
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues) {
    ACCESS_LOOP("fmi3GetInt32", model_get_integer(inst, valueReferences[i], &values[i]))
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues) {
    ACCESS_LOOP("fmi3SetInt32", model_set_integer(inst, valueReferences[i], values[i]))
}

/* Variable types no model uses (String comes with the shared glue). */
FMI3_NO_OTHER_NUMERIC_TYPES
FMI3_NO_TYPE(fmi3GetBoolean, fmi3SetBoolean, fmi3Boolean)

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *inst = (Instance *)instance;
    ModelStatus status;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (unusable(inst, "fmi3DoStep")) return fmi3Error;
    status = checked_step(inst, "fmi3DoStep", currentCommunicationPoint, communicationStepSize);
    if (status == MODEL_ERROR && inst->phase != PHASE_FAILED) return fmi3Error; /* refused: not in Step Mode */
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = inst->last_successful_time;
    return (fmi3Status)status;
}

#endif /* FMI3_COMMON_H */
