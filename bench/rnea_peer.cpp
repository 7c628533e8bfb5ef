// Peer for `make bench`: Pinocchio's C++ rnea on the same states as the table, same machine, same run.
// Usage: rnea_peer ROBOT.urdf STATES.txt REPEATS  (states: 3n numbers per line: q, qd, qdd)
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <cstdlib>
#include "peer_states.hpp"

int main(int argc, char **argv)
{
    if (argc != 4) { std::fprintf(stderr, "usage: rnea_peer URDF STATES REPEATS\n"); return 2; }
    pinocchio::Model model;
    pinocchio::urdf::buildModel(argv[1], model);
    pinocchio::Data data(model);
    const int n = model.nv;
    const PeerStates st = read_states(argv[2], n);
    time_per_call(st, std::atoi(argv[3]), [&](const Eigen::VectorXd &q, const Eigen::VectorXd &v, const Eigen::VectorXd &a) {
        return pinocchio::rnea(model, data, q, v, a)[0];
    });
    return 0;
}
