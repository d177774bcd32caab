/* FMI 3.0 functions that every compiled FMU of the project implements alike (see
 * fmi2_glue_common.h for the FMI 2.0 twin): version query, debug logging, Scheduled
 * Execution (refused), termination, freeing the instance, String, Binary and Clock
 * access (no model has such variables), variable dependencies, the FMU state
 * functions, the configuration and clock functions and the derivatives (all
 * refused).  Included once per FMU, after the glue has defined what fmi_glue_core.h
 * asks for.  Functions that take an fmi3Instance name it `instance` (INSTANCE
 * relies on it). */
#ifndef FMI3_GLUE_COMMON_H
#define FMI3_GLUE_COMMON_H

#include "fmi3Functions.h"
#include "fmi_glue_core.h"

static void glue_vlog(Instance *inst, int status, const char *format, va_list args) {
    fmi3LogMessageCallback logger = (fmi3LogMessageCallback)inst->logger;
    char message[512];
    if (!logger || (status == GLUE_OK && !inst->logging_on)) return;
    vsnprintf(message, sizeof message, format, args);
    logger(inst->environment, (fmi3Status)status, category_of_status[status], message);
}

/* Declares `inst` from `instance`; returns fmi3Error for no instance or a failed one. */
#define INSTANCE(function)                 \
    Instance *inst = (Instance *)instance; \
    if (unusable(inst, function)) return fmi3Error

static fmi3Status unsupported(fmi3Instance instance, const char *function) {
    if (instance) glue_log((Instance *)instance, fmi3Error, "%s is not supported", function);
    return fmi3Error;
}

/* Accessors of a variable type the model does not have: only empty requests succeed. */
#define FMI3_NO_GET(name, T)                                                                      \
    fmi3Status name(fmi3Instance instance, const fmi3ValueReference valueReferences[],             \
                    size_t nValueReferences, T values[], size_t nValues) {                         \
        (void)valueReferences; (void)values; (void)nValues;                                        \
        return nValueReferences ? unsupported(instance, #name) : fmi3OK;                           \
    }
#define FMI3_NO_SET(name, T)                                                                      \
    fmi3Status name(fmi3Instance instance, const fmi3ValueReference valueReferences[],             \
                    size_t nValueReferences, const T values[], size_t nValues) {                   \
        (void)valueReferences; (void)values; (void)nValues;                                        \
        return nValueReferences ? unsupported(instance, #name) : fmi3OK;                           \
    }
#define FMI3_NO_TYPE(get, set, T) FMI3_NO_GET(get, T) FMI3_NO_SET(set, T)

/* The numeric types besides Float64 and Int32, which no compiled FMU of the project uses. */
#define FMI3_NO_OTHER_NUMERIC_TYPES                          \
    FMI3_NO_TYPE(fmi3GetFloat32, fmi3SetFloat32, fmi3Float32) \
    FMI3_NO_TYPE(fmi3GetInt8, fmi3SetInt8, fmi3Int8)          \
    FMI3_NO_TYPE(fmi3GetUInt8, fmi3SetUInt8, fmi3UInt8)       \
    FMI3_NO_TYPE(fmi3GetInt16, fmi3SetInt16, fmi3Int16)       \
    FMI3_NO_TYPE(fmi3GetUInt16, fmi3SetUInt16, fmi3UInt16)    \
    FMI3_NO_TYPE(fmi3GetUInt32, fmi3SetUInt32, fmi3UInt32)    \
    FMI3_NO_TYPE(fmi3GetInt64, fmi3SetInt64, fmi3Int64)       \
    FMI3_NO_TYPE(fmi3GetUInt64, fmi3SetUInt64, fmi3UInt64)

/* A function without arguments but the instance that the FMU does not support. */
#define FMI3_UNSUPPORTED_0(name) \
    fmi3Status name(fmi3Instance instance) { return unsupported(instance, #name); }

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    (void)nCategories; (void)categories;
    if (!instance) return fmi3Error;
    ((Instance *)instance)->logging_on = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                               "Scheduled Execution is not supported");
    return NULL;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    INSTANCE("fmi3Terminate");
    inst->phase = PHASE_TERMINATED;
    return fmi3OK;
}

void fmi3FreeInstance(fmi3Instance instance) { glue_free_instance((Instance *)instance); }

FMI3_NO_TYPE(fmi3GetString, fmi3SetString, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues) {
    (void)valueReferences; (void)valueSizes; (void)values; (void)nValues;
    return nValueReferences ? unsupported(instance, "fmi3GetBinary") : fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)valueReferences; (void)valueSizes; (void)values; (void)nValues;
    return nValueReferences ? unsupported(instance, "fmi3SetBinary") : fmi3OK;
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[]) {
    (void)valueReferences; (void)values;
    return nValueReferences ? unsupported(instance, "fmi3GetClock") : fmi3OK;
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[]) {
    (void)valueReferences; (void)values;
    return nValueReferences ? unsupported(instance, "fmi3SetClock") : fmi3OK;
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference; (void)nDependencies;
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    return unsupported(instance, "fmi3GetVariableDependencies");
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    INSTANCE("fmi3GetFMUState");
    if (!FMUState || !glue_copy_to_state(FMUState, &inst->s)) return fmi3Error;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    INSTANCE("fmi3SetFMUState");
    if (!FMUState) return fmi3Error;
    memcpy(&inst->s, FMUState, sizeof(Snapshot));
    glue_state_restored(inst);
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    (void)instance;
    if (FMUState) {
        free(*FMUState);
        *FMUState = NULL;
    }
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    (void)instance; (void)FMUState;
    *size = sizeof(Snapshot);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    if (!FMUState || size != sizeof(Snapshot)) return unsupported(instance, "fmi3SerializeFMUState of this size");
    memcpy(serializedState, FMUState, sizeof(Snapshot));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    if (size != sizeof(Snapshot)) return unsupported(instance, "fmi3DeserializeFMUState of this size");
    return glue_copy_to_state(FMUState, serializedState) ? fmi3OK : fmi3Error;
}

#define FMI3_UNSUPPORTED_DERIVATIVE(name)                                                           \
    fmi3Status name(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,   \
                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],     \
                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {                 \
        (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed;                   \
        (void)nSeed; (void)sensitivity; (void)nSensitivity;                                         \
        return unsupported(instance, #name);                                                        \
    }
FMI3_UNSUPPORTED_DERIVATIVE(fmi3GetDirectionalDerivative)
FMI3_UNSUPPORTED_DERIVATIVE(fmi3GetAdjointDerivative)

FMI3_UNSUPPORTED_0(fmi3EnterConfigurationMode)
FMI3_UNSUPPORTED_0(fmi3ExitConfigurationMode)
FMI3_UNSUPPORTED_0(fmi3EvaluateDiscreteStates)
FMI3_UNSUPPORTED_0(fmi3EnterStepMode)

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences; (void)nValueReferences; (void)intervals; (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalDecimal");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions; (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalFraction");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    return unsupported(instance, "fmi3GetShiftDecimal");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3GetShiftFraction");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    (void)valueReferences; (void)nValueReferences; (void)intervals;
    return unsupported(instance, "fmi3SetIntervalDecimal");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3SetIntervalFraction");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    return unsupported(instance, "fmi3SetShiftDecimal");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3SetShiftFraction");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    return unsupported(instance, "fmi3ActivateModelPartition");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues) {
    (void)valueReferences; (void)nValueReferences; (void)orders; (void)values; (void)nValues;
    return unsupported(instance, "fmi3GetOutputDerivatives");
}

#endif /* FMI3_GLUE_COMMON_H */
