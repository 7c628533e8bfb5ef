// Peer for `make bench`: Pinocchio's CppADCodeGen-generated RNEA (the fastest full calculation),
// on the same states as the table. Usage: codegen_peer ROBOT.urdf STATES.txt REPEATS
// It generates and compiles its evaluation library in the current directory.
#include <pinocchio/codegen/cppadcg-algo.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <cstdlib>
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
    time_per_call(st, std::atoi(argv[3]), [&](const Eigen::VectorXd &q, const Eigen::VectorXd &v, const Eigen::VectorXd &a) {
        rnea.evalFunction(q, v, a);
        return rnea.res[0];
    });
    return 0;
}
