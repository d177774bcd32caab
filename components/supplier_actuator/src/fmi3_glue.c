/* FMI 3.0 Co-Simulation interface of the supplier actuator (no Event Mode, no early
 * return).  Value reference 0 is the independent variable `time`. */
#include <math.h>

#include "instance.h"
#include "fmi3_glue_common.h" /* components/common/fmi_c */
#include "fmi3_co_simulation_only.h"

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String token, fmi3String resourcePath,
                                          fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment env, fmi3LogMessageCallback logMessage) {
    (void)instanceName; (void)token; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage) logMessage(env, fmi3Error, "logStatusError", "this FMU offers Co-Simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String token, fmi3String resourcePath,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference required[],
                                         size_t nRequired, fmi3InstanceEnvironment env,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance *inst;
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)required; (void)nRequired;
    (void)intermediateUpdate;
    if (eventModeUsed || !token || strcmp(token, MODEL_TOKEN) != 0) {
        if (logMessage) logMessage(env, fmi3Error, "logStatusError", eventModeUsed
                                   ? "Event Mode is not supported (hasEventMode=false)"
                                   : "instantiation token does not match the model description");
        return NULL;
    }
    inst = glue_new_instance(instanceName, loggingOn, env, (void (*)(void))logMessage);
    if (!inst) return NULL;
    act_defaults(&inst->s.a);
    inst->dirty = 1;
    inst->phase = PHASE_INSTANTIATED;
    return inst;
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    INSTANCE("fmi3EnterInitializationMode");
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    inst->s.time = startTime;
    inst->phase = PHASE_INITIALIZATION;
    inst->dirty = 1;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    const char *problem;
    INSTANCE("fmi3ExitInitializationMode");
    problem = act_check(&inst->s.a);
    if (problem[0]) {
        glue_log(inst, fmi3Error, "supplier actuator: %s", problem);
        inst->phase = PHASE_FAILED;
        return fmi3Error;
    }
    act_settle(&inst->s.a);
    inst->phase = PHASE_STEPPING;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    INSTANCE("fmi3Reset");
    memset(&inst->s, 0, sizeof inst->s);
    act_defaults(&inst->s.a);
    inst->phase = PHASE_INSTANTIATED;
    inst->dirty = 1;
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    size_t i;
    INSTANCE("fmi3GetFloat64");
    if (nValues != nvr) return unsupported(instance, "fmi3GetFloat64 of arrays");
    refresh(inst);
    for (i = 0; i < nvr; i++) {
        double *p = vr[i] == 0 ? &inst->s.time : real_ref(&inst->s.a, vr[i], NULL);
        if (!p) return unsupported(instance, "fmi3GetFloat64 of this value reference");
        values[i] = *p;
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    size_t i;
    INSTANCE("fmi3SetFloat64");
    if (nValues != nvr) return unsupported(instance, "fmi3SetFloat64 of arrays");
    for (i = 0; i < nvr; i++) {
        int causality;
        double *p = real_ref(&inst->s.a, vr[i], &causality);
        if (!p || !settable(inst, causality)) {
            glue_log(inst, fmi3Error, "fmi3SetFloat64: value reference %u cannot be set now", vr[i]);
            return fmi3Error;
        }
        *p = values[i];
    }
    inst->dirty = 1;
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[],
                        size_t nValues) {
    size_t i;
    INSTANCE("fmi3GetInt32");
    if (nValues != nvr) return fmi3Error;
    for (i = 0; i < nvr; i++) {
        int *p = int_ref(&inst->s.a, vr[i], NULL);
        if (!p) return unsupported(instance, "fmi3GetInt32 of this value reference");
        values[i] = *p;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 values[], size_t nValues) {
    size_t i;
    INSTANCE("fmi3SetInt32");
    if (nValues != nvr) return fmi3Error;
    for (i = 0; i < nvr; i++) {
        int causality;
        int *p = int_ref(&inst->s.a, vr[i], &causality);
        if (!p || !settable(inst, causality)) return unsupported(instance, "fmi3SetInt32 of this value reference now");
        *p = values[i];
    }
    inst->dirty = 1;
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues) {
    size_t i;
    INSTANCE("fmi3GetBoolean");
    if (nValues != nvr) return fmi3Error;
    refresh(inst);
    for (i = 0; i < nvr; i++) {
        int *p = bool_ref(&inst->s.a, vr[i], NULL);
        if (!p) return unsupported(instance, "fmi3GetBoolean of this value reference");
        values[i] = *p != 0;
    }
    return fmi3OK;
}

/* Types the model does not use (String comes with the shared glue). */
FMI3_NO_OTHER_NUMERIC_TYPES
FMI3_NO_SET(fmi3SetBoolean, fmi3Boolean)

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    INSTANCE("fmi3DoStep");
    (void)noSetPrior;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = inst->s.time;
    if (inst->phase != PHASE_STEPPING || !(h > 0.0)) {
        glue_log(inst, fmi3Error, "fmi3DoStep: not in Step Mode or step size %g <= 0", h);
        return fmi3Error;
    }
    act_step(&inst->s.a, h);
    inst->s.time = t + h;
    *lastSuccessfulTime = inst->s.time;
    return fmi3OK;
}
