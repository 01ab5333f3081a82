/* fmi2_cycles.c - instantiate and free one FMU many times in a C process, then exit normally.
 *
 * usage: fmi2_cycles BINARY GUID RESOURCES_URI CYCLES
 *
 * Each cycle goes fmi2Instantiate, fmi2SetupExperiment, fmi2Enter/ExitInitializationMode,
 * one fmi2DoStep of 0.1 s, fmi2Terminate, fmi2FreeInstance.  The library stays loaded (as
 * an FMI host keeps it), and main returns 0, so that the C runtime's exit handlers and the
 * library's destructors run as in any host: the exit code tells whether they did so cleanly.
 * A status above fmi2Warning ends the run with exit code 2; a missing symbol with 3.
 */
#include "fmi2_host.h"

#define CHECK(call, what)                                               \
    do {                                                                \
        if ((call) > fmi2Warning) {                                     \
            fprintf(stderr, "cycle %ld: %s failed\n", k, what);         \
            return 2;                                                   \
        }                                                               \
    } while (0)

int main(int argc, char **argv)
{
    long cycles, k = 0;
    if (argc != 5 || (cycles = atol(argv[4])) < 1) {
        fprintf(stderr, "usage: %s BINARY GUID RESOURCES_URI CYCLES\n", argv[0]);
        return 1;
    }
    Fmi2 fmu;
    load_fmi2(argv[1], &fmu);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    for (k = 0; k < cycles; k++) {
        fmi2Component c = fmu.instantiate("cycle", fmi2CoSimulation, argv[2], argv[3], &cb, 0, 0);
        if (!c) {
            fprintf(stderr, "cycle %ld: fmi2Instantiate failed\n", k);
            return 2;
        }
        CHECK(fmu.setup(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
        CHECK(fmu.enter(c), "fmi2EnterInitializationMode");
        CHECK(fmu.exit_init(c), "fmi2ExitInitializationMode");
        CHECK(fmu.do_step(c, 0.0, 0.1, 1), "fmi2DoStep");
        CHECK(fmu.terminate(c), "fmi2Terminate");
        fmu.free_instance(c);
    }
    printf("%ld cycles\n", cycles);
    return 0;
}
