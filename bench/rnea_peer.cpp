// Peer for `make bench`: Pinocchio's C++ rnea on the same states as the table, same machine, same run.
// Usage: rnea_peer ROBOT.urdf STATES.txt REPEATS  (states: 3n numbers per line: q, qd, qdd)
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <vector>

int main(int argc, char **argv)
{
    if (argc != 4) { std::fprintf(stderr, "usage: rnea_peer URDF STATES REPEATS\n"); return 2; }
    pinocchio::Model model;
    pinocchio::urdf::buildModel(argv[1], model);
    pinocchio::Data data(model);
    const int n = model.nv;
    std::ifstream in(argv[2]);
    std::vector<Eigen::VectorXd> q, v, a;
    for (;;) {
        Eigen::VectorXd qi(n), vi(n), ai(n);
        bool ok = true;
        for (int i = 0; i < n && ok; ++i) ok = bool(in >> qi[i]);
        for (int i = 0; i < n && ok; ++i) ok = bool(in >> vi[i]);
        for (int i = 0; i < n && ok; ++i) ok = bool(in >> ai[i]);
        if (!ok) break;
        q.push_back(qi); v.push_back(vi); a.push_back(ai);
    }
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
