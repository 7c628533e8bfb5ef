#define _POSIX_C_SOURCE 199309L
/* Times cstab_<name>_torque over states read from a file (3n numbers per line).
   Built by bench/run.py with -DCSTAB_HEADER="x.h" -DPREFIX=cstab_x -DDOF=n. */
#include CSTAB_HEADER
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define REAL CAT(PREFIX, _real)
#define TORQUE CAT(PREFIX, _torque)
#define MAX_STATES 4096

static REAL states[MAX_STATES][3][DOF];

int main(int argc, char **argv)
{
    FILE *f;
    int count = 0, i, r, repeats;
    double x, sink = 0, ns;
    struct timespec t0, t1;
    REAL tau[DOF];
    if (argc != 3) {
        fprintf(stderr, "usage: table_bench STATES REPEATS\n");
        return 2;
    }
    f = fopen(argv[1], "r");
    repeats = atoi(argv[2]);
    if (!f)
        return 1;
    while (count < MAX_STATES) {
        for (i = 0; i < 3 * DOF; ++i) {
            if (fscanf(f, "%lf", &x) != 1)
                goto done;
            states[count][i / DOF][i % DOF] = (REAL)x;
        }
        ++count;
    }
done:
    fclose(f);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (r = 0; r < repeats; ++r)
        for (i = 0; i < count; ++i) {
            TORQUE(states[i][0], states[i][1], states[i][2], tau);
            sink += (double)tau[0];
        }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    ns = (double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec);
    printf("%.3f %.17g\n", ns / ((double)repeats * count), sink);
    return 0;
}
