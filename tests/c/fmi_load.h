/* Loading an FMU's shared library and resolving the FMI 2.0 / 3.0 co-simulation functions that the C test
 * drivers and the benchmark floor call (tests/c/fmi_importer.c, tests/c/fmu_stress.c, benchmarks/floor.c): one
 * table of function pointers over both versions, filled by fmi_api_load. Portable C11: LoadLibrary on Windows,
 * dlopen elsewhere. Header only (each driver is one source file compiled on its own, for every platform of
 * tests/cross_importer.py).
 */
#ifndef FRICTIONFMU_TESTS_FMI_LOAD_H
#define FRICTIONFMU_TESTS_FMI_LOAD_H

#include <stddef.h>
#include <stdio.h>
#include <string.h>
#if defined(_WIN32)
#include <windows.h>
#else
#include <dlfcn.h>
#endif

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

_Static_assert(sizeof(void *) == sizeof(fmi2DoStepTYPE *), "a function pointer fits an object pointer's bytes");

typedef struct {
    /* FMI 2 */
    fmi2InstantiateTYPE *instantiate2;
    fmi2FreeInstanceTYPE *free2;
    fmi2SetupExperimentTYPE *setup2;
    fmi2EnterInitializationModeTYPE *enter2;
    fmi2ExitInitializationModeTYPE *exit2;
    fmi2TerminateTYPE *terminate2;
    fmi2ResetTYPE *reset2;
    fmi2SetRealTYPE *set_real2;
    fmi2GetRealTYPE *get_real2;
    fmi2GetIntegerTYPE *get_int2;
    fmi2DoStepTYPE *do_step2;
    fmi2GetRealStatusTYPE *real_status2;
    fmi2GetFMUstateTYPE *get_state2;
    fmi2SetFMUstateTYPE *set_state2;
    fmi2FreeFMUstateTYPE *free_state2;
    fmi2SerializedFMUstateSizeTYPE *ser_size2;
    fmi2SerializeFMUstateTYPE *serialize2;
    fmi2DeSerializeFMUstateTYPE *deserialize2;
    /* FMI 3 */
    fmi3InstantiateCoSimulationTYPE *instantiate3;
    fmi3FreeInstanceTYPE *free3;
    fmi3EnterInitializationModeTYPE *enter3;
    fmi3ExitInitializationModeTYPE *exit3;
    fmi3TerminateTYPE *terminate3;
    fmi3ResetTYPE *reset3;
    fmi3SetFloat64TYPE *set_real3;
    fmi3GetFloat64TYPE *get_real3;
    fmi3GetInt32TYPE *get_int3;
    fmi3DoStepTYPE *do_step3;
    fmi3GetFMUStateTYPE *get_state3;
    fmi3SetFMUStateTYPE *set_state3;
    fmi3FreeFMUStateTYPE *free_state3;
    fmi3SerializedFMUStateSizeTYPE *ser_size3;
    fmi3SerializeFMUStateTYPE *serialize3;
    fmi3DeserializeFMUStateTYPE *deserialize3;
} FmiApi;

/* The shared library at path, or NULL. */
static inline void *fmi_lib_open(const char *path) {
#if defined(_WIN32)
    return (void *)LoadLibraryA(path);
#else
    return dlopen(path, RTLD_NOW | RTLD_LOCAL);
#endif
}

static inline void fmi_lib_close(void *lib) {
#if defined(_WIN32)
    FreeLibrary((HMODULE)lib);
#else
    dlclose(lib);
#endif
}

/* Why the last fmi_lib_open failed, as far as the platform says. */
static inline const char *fmi_lib_error(void) {
#if defined(_WIN32)
    return "LoadLibrary failed";
#else
    const char *e = dlerror();
    return e ? e : "(no message)";
#endif
}

/* Every function of FMI version ver (2 or 3) from lib into *api (the other version's stay NULL): 0, or -1
 * after naming the library and the first function it does not export on stderr, prefixed by who. */
static inline int fmi_api_load(FmiApi *api, void *lib, int ver, const char *who, const char *path) {
    static const struct {
        int ver;
        size_t offset;
        const char *name;
    } symbols[] = {
        {2, offsetof(FmiApi, instantiate2), "fmi2Instantiate"},
        {2, offsetof(FmiApi, free2), "fmi2FreeInstance"},
        {2, offsetof(FmiApi, setup2), "fmi2SetupExperiment"},
        {2, offsetof(FmiApi, enter2), "fmi2EnterInitializationMode"},
        {2, offsetof(FmiApi, exit2), "fmi2ExitInitializationMode"},
        {2, offsetof(FmiApi, terminate2), "fmi2Terminate"},
        {2, offsetof(FmiApi, reset2), "fmi2Reset"},
        {2, offsetof(FmiApi, set_real2), "fmi2SetReal"},
        {2, offsetof(FmiApi, get_real2), "fmi2GetReal"},
        {2, offsetof(FmiApi, get_int2), "fmi2GetInteger"},
        {2, offsetof(FmiApi, do_step2), "fmi2DoStep"},
        {2, offsetof(FmiApi, real_status2), "fmi2GetRealStatus"},
        {2, offsetof(FmiApi, get_state2), "fmi2GetFMUstate"},
        {2, offsetof(FmiApi, set_state2), "fmi2SetFMUstate"},
        {2, offsetof(FmiApi, free_state2), "fmi2FreeFMUstate"},
        {2, offsetof(FmiApi, ser_size2), "fmi2SerializedFMUstateSize"},
        {2, offsetof(FmiApi, serialize2), "fmi2SerializeFMUstate"},
        {2, offsetof(FmiApi, deserialize2), "fmi2DeSerializeFMUstate"},
        {3, offsetof(FmiApi, instantiate3), "fmi3InstantiateCoSimulation"},
        {3, offsetof(FmiApi, free3), "fmi3FreeInstance"},
        {3, offsetof(FmiApi, enter3), "fmi3EnterInitializationMode"},
        {3, offsetof(FmiApi, exit3), "fmi3ExitInitializationMode"},
        {3, offsetof(FmiApi, terminate3), "fmi3Terminate"},
        {3, offsetof(FmiApi, reset3), "fmi3Reset"},
        {3, offsetof(FmiApi, set_real3), "fmi3SetFloat64"},
        {3, offsetof(FmiApi, get_real3), "fmi3GetFloat64"},
        {3, offsetof(FmiApi, get_int3), "fmi3GetInt32"},
        {3, offsetof(FmiApi, do_step3), "fmi3DoStep"},
        {3, offsetof(FmiApi, get_state3), "fmi3GetFMUState"},
        {3, offsetof(FmiApi, set_state3), "fmi3SetFMUState"},
        {3, offsetof(FmiApi, free_state3), "fmi3FreeFMUState"},
        {3, offsetof(FmiApi, ser_size3), "fmi3SerializedFMUStateSize"},
        {3, offsetof(FmiApi, serialize3), "fmi3SerializeFMUState"},
        {3, offsetof(FmiApi, deserialize3), "fmi3DeserializeFMUState"},
    };
    memset(api, 0, sizeof *api);
    if (ver != 2 && ver != 3) {
        fprintf(stderr, "%s: VERSION must be 2 or 3, got %d\n", who, ver);
        return -1;
    }
    for (size_t i = 0; i < sizeof symbols / sizeof symbols[0]; i++) {
        if (symbols[i].ver != ver) continue;
#if defined(_WIN32)
        FARPROC p = GetProcAddress((HMODULE)lib, symbols[i].name);
#else
        void *p = dlsym(lib, symbols[i].name);
#endif
        if (p == NULL) {
            fprintf(stderr, "%s: %s does not export %s\n", who, path, symbols[i].name);
            return -1;
        }
        /* every member is a function pointer: the address goes in as bytes, without a pedantic cast */
        memcpy((char *)api + symbols[i].offset, &p, sizeof p);
    }
    return 0;
}

#endif
