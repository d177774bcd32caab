/* FMI 3.0 Model Exchange and Event Mode functions of an FMU that offers
 * Co-Simulation without Event Mode: all refused.  Included after fmi3_glue_common.h. */
#ifndef FMI3_CO_SIMULATION_ONLY_H
#define FMI3_CO_SIMULATION_ONLY_H

#include "fmi3_glue_common.h"

FMI3_UNSUPPORTED_0(fmi3EnterEventMode)
FMI3_UNSUPPORTED_0(fmi3EnterContinuousTimeMode)

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime) {
    (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged; (void)nextEventTimeDefined; (void)nextEventTime;
    return unsupported(instance, "fmi3UpdateDiscreteStates");
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return unsupported(instance, "fmi3CompletedIntegratorStep");
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    (void)time;
    return unsupported(instance, "fmi3SetTime");
}

/* The state-vector functions. */
#define FMI3_UNSUPPORTED_ARRAY(name, T)                            \
    fmi3Status name(fmi3Instance instance, T values[], size_t n) { \
        (void)values; (void)n;                                     \
        return unsupported(instance, #name);                       \
    }

FMI3_UNSUPPORTED_ARRAY(fmi3SetContinuousStates, const fmi3Float64)
FMI3_UNSUPPORTED_ARRAY(fmi3GetContinuousStateDerivatives, fmi3Float64)
FMI3_UNSUPPORTED_ARRAY(fmi3GetEventIndicators, fmi3Float64)
FMI3_UNSUPPORTED_ARRAY(fmi3GetContinuousStates, fmi3Float64)
FMI3_UNSUPPORTED_ARRAY(fmi3GetNominalsOfContinuousStates, fmi3Float64)

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    (void)nEventIndicators;
    return unsupported(instance, "fmi3GetNumberOfEventIndicators");
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetNumberOfContinuousStates");
}

#endif /* FMI3_CO_SIMULATION_ONLY_H */
