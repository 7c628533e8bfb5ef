#define _POSIX_C_SOURCE 199309L
/* Times a cstab header's torque (or gravity) against its _loaded variant, on the same states and
   loads, in one program built with one set of flags.
   Usage: payload_bench plain|loaded torque|gravity STATES LOADS REPEATS
   STATES holds 3n numbers per line (q, qd, qdd); LOADS 10 per line (mass, com, inertia about the
   com). Prints the fastest of 7 rounds [ns per call]. With `values` instead of plain|loaded,
   prints the loaded torque (or gravity) of every state (n numbers a line), to check against
   rnea (or computeGeneralizedGravity).
   Built by bench/run.py with -DCSTAB_HEADER="x.h" -DPREFIX=cstab_x -DDOF=n. */
#include CSTAB_HEADER
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define REAL CAT(PREFIX, _real)
#define LOAD CAT(PREFIX, _payload)
#define MAX_STATES 2048

static REAL states[MAX_STATES][3][DOF];
static LOAD loads[MAX_STATES];

static int read_all(const char *path, const char *loads_path)
{
    FILE *f = fopen(path, "r"), *g = fopen(loads_path, "r");
    int count = 0, i;
    double x;
    if (!f || !g)
        return -1;
    while (count < MAX_STATES) {
        for (i = 0; i < 3 * DOF; ++i) {
            if (fscanf(f, "%lf", &x) != 1)
                goto done;
            states[count][i / DOF][i % DOF] = (REAL)x;
        }
        for (i = 0; i < 10; ++i) {
            if (fscanf(g, "%lf", &x) != 1)
                goto done;
            if (i == 0)
                loads[count].mass = (REAL)x;
            else if (i < 4)
                loads[count].com[i - 1] = (REAL)x;
            else
                loads[count].inertia[i - 4] = (REAL)x;
        }
        ++count;
    }
done:
    fclose(f);
    fclose(g);
    return count;
}

int main(int argc, char **argv)
{
    int loaded, gravity, count, repeats, r, k, i, j;
    REAL out[DOF];
    volatile REAL sink = 0;
    double best = 1e300;
    if (argc != 6)
        return 2;
    loaded = !strcmp(argv[1], "loaded");
    gravity = !strcmp(argv[2], "gravity");
    count = read_all(argv[3], argv[4]);
    repeats = atoi(argv[5]);
    if (count <= 0)
        return 3;
    if (!strcmp(argv[1], "values")) {
        for (i = 0; i < count; ++i) {
            if (gravity)
                CAT(PREFIX, _gravity_loaded)(states[i][0], &loads[i], out);
            else
                CAT(PREFIX, _torque_loaded)(states[i][0], states[i][1], states[i][2], &loads[i], out);
            for (j = 0; j < DOF; ++j)
                printf("%.17g ", (double)out[j]);
            printf("\n");
        }
        return 0;
    }
    for (r = 0; r < 7; ++r) {
        struct timespec a, b;
        double ns;
        clock_gettime(CLOCK_MONOTONIC, &a);
        for (k = 0; k < repeats; ++k)
            for (i = 0; i < count; ++i) {
                if (gravity && loaded)
                    CAT(PREFIX, _gravity_loaded)(states[i][0], &loads[i], out);
                else if (gravity)
                    CAT(PREFIX, _gravity)(states[i][0], out);
                else if (loaded)
                    CAT(PREFIX, _torque_loaded)(states[i][0], states[i][1], states[i][2], &loads[i], out);
                else
                    CAT(PREFIX, _torque)(states[i][0], states[i][1], states[i][2], out);
                sink += out[DOF - 1];
            }
        clock_gettime(CLOCK_MONOTONIC, &b);
        ns = ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / ((double)repeats * count);
        if (ns < best)
            best = ns;
    }
    printf("%.2f\n", best);
    return 0;
}
