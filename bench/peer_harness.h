/* What bench/compute_bench.c and bench/kinematics_bench.c share: the signature of CppADCodeGen's
   generated functions (bench/codegen_sources.cpp), calling one, reading states, naming parts. Include after <stdio.h> and <string.h>. */
#ifndef CSTAB_BENCH_PEER_HARNESS_H
#define CSTAB_BENCH_PEER_HARNESS_H

struct LangCAtomicFun {
    void *libModel;
    int (*forward)(void *, int, int, int, const void *, void *);
    int (*reverse)(void *, int, int, const void *, void *, const void *);
};
typedef void (*generated_fn)(double const *const *in, double *const *out, struct LangCAtomicFun atomicFun);
static struct LangCAtomicFun no_atomic_functions;

/* A generated function at inputs `in` (in[0], as CppADCodeGen passes them), its outputs into out. */
static void call_generated(generated_fn fn, const double *in, double *out)
{
    const double *ins[1];
    double *outs[1];
    ins[0] = in;
    outs[0] = out;
    fn(ins, outs, no_atomic_functions);
}

/* Up to `most` rows of `width` numbers from a text file into dest (row k at dest + k * stride):
   how many, or -1 if it cannot be read. */
static int read_rows(const char *path, int width, double *dest, int stride, int most)
{
    FILE *f = fopen(path, "r");
    int count = 0, i;
    if (!f)
        return -1;
    while (count < most) {
        for (i = 0; i < width; ++i)
            if (fscanf(f, "%lf", &dest[count * stride + i]) != 1)
                goto done;
        ++count;
    }
done:
    fclose(f);
    return count;
}

/* The states (rows of `width` numbers) into raw and the same states as the peer takes them (rows of
   peer_width) into peer, up to `most`: how many, or -1 where a file cannot be read or they differ. */
static int read_states(const char *states, double *raw, int width, const char *peers, double *peer, int peer_width,
                       int most)
{
    const int count = read_rows(states, width, raw, width, most);
    return count > 0 && read_rows(peers, peer_width, peer, peer_width, most) == count ? count : -1;
}

/* Checks a harness's arguments (MODE PART STATES PEER_STATES REPEATS: argc 6, PART among
   names[0 .. parts - 1]) and sets *part: 0, or 2 (the exit status) after printing `usage`. */
static int harness_arguments(int argc, char **argv, const char *usage, const char *const *names, int parts, int *part)
{
    if (argc != 6) {
        fprintf(stderr, "usage: %s\n", usage);
        return 2;
    }
    for (*part = 0; *part < parts && strcmp(argv[2], names[*part]) != 0; ++*part)
        ;
    return *part < parts ? 0 : 2;
}

#endif
