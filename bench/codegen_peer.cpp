// Peer for `make bench`: Pinocchio's CppADCodeGen-generated RNEA (the fastest full calculation),
// on the same states as the table. Usage: codegen_peer ROBOT.urdf STATES.txt REPEATS
// It generates and compiles its evaluation library in the current directory.
#include <pinocchio/codegen/cppadcg-algo.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <chrono>
#include <cstdio>
#include "peer_states.hpp"

// The generated function's output is protected: expose it.
struct Rnea : pinocchio::CodeGenRNEA<double>
{
    using pinocchio::CodeGenRNEA<double>::CodeGenRNEA;
    using pinocchio::CodeGenRNEA<double>::res;
};

int main(int argc, char **argv)
{
    if (argc != 4) { std::fprintf(stderr, "usage: codegen_peer URDF STATES REPEATS\n"); return 2; }
    pinocchio::Model model;
    pinocchio::urdf::buildModel(argv[1], model);
    Rnea rnea(model);
    rnea.initLib();
    rnea.loadLib();
    const int n = model.nv;
    const PeerStates st = read_states(argv[2], n);
    const auto &q = st.q, &v = st.v, &a = st.a;
    const int repeats = std::atoi(argv[3]);
    double sink = 0;
    auto start = std::chrono::steady_clock::now();
    for (int r = 0; r < repeats; ++r)
        for (std::size_t s = 0; s < q.size(); ++s) {
            rnea.evalFunction(q[s], v[s], a[s]);
            sink += rnea.res[0];
        }
    auto stop = std::chrono::steady_clock::now();
    const double ns = std::chrono::duration<double, std::nano>(stop - start).count();
    std::printf("%.3f %.17g\n", ns / (double(repeats) * double(q.size())), sink);
    return 0;
}
