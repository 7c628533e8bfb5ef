// Peer for `make bench`: Pinocchio's C++ rnea on the same states as the table, same machine, same run.
// Usage: rnea_peer ROBOT.urdf STATES.txt REPEATS  (states: 3n numbers per line: q, qd, qdd)
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <chrono>
#include <cstdio>
#include "peer_states.hpp"

int main(int argc, char **argv)
{
    if (argc != 4) { std::fprintf(stderr, "usage: rnea_peer URDF STATES REPEATS\n"); return 2; }
    pinocchio::Model model;
    pinocchio::urdf::buildModel(argv[1], model);
    pinocchio::Data data(model);
    const int n = model.nv;
    const PeerStates st = read_states(argv[2], n);
    const auto &q = st.q, &v = st.v, &a = st.a;
    const int repeats = std::atoi(argv[3]);
    double sink = 0;
    auto start = std::chrono::steady_clock::now();
    for (int r = 0; r < repeats; ++r)
        for (std::size_t s = 0; s < q.size(); ++s)
            sink += pinocchio::rnea(model, data, q[s], v[s], a[s])[0];
    auto stop = std::chrono::steady_clock::now();
    const double ns = std::chrono::duration<double, std::nano>(stop - start).count();
    std::printf("%.3f %.17g\n", ns / (double(repeats) * double(q.size())), sink);
    return 0;
}
