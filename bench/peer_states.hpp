// States for the C++ peers of `make bench`: 3n numbers per line (q, qd, qdd), as table_bench.c reads them.
#pragma once
#include <Eigen/Core>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <vector>

struct PeerStates
{
    std::vector<Eigen::VectorXd> q, v, a;
};

inline PeerStates read_states(const char *path, int n)
{
    PeerStates s;
    std::ifstream in(path);
    for (;;) {
        Eigen::VectorXd qi(n), vi(n), ai(n);
        bool ok = true;
        for (int i = 0; i < n && ok; ++i) ok = bool(in >> qi[i]);
        for (int i = 0; i < n && ok; ++i) ok = bool(in >> vi[i]);
        for (int i = 0; i < n && ok; ++i) ok = bool(in >> ai[i]);
        if (!ok) break;
        s.q.push_back(qi);
        s.v.push_back(vi);
        s.a.push_back(ai);
    }
    return s;
}

// Calls torque(q, v, a) -> first torque for every state, `repeats` times; prints ns per call and a checksum.
template <typename Torque>
void time_per_call(const PeerStates &s, int repeats, Torque torque)
{
    double sink = 0;
    const auto start = std::chrono::steady_clock::now();
    for (int r = 0; r < repeats; ++r)
        for (std::size_t k = 0; k < s.q.size(); ++k)
            sink += torque(s.q[k], s.v[k], s.a[k]);
    const auto stop = std::chrono::steady_clock::now();
    const double ns = std::chrono::duration<double, std::nano>(stop - start).count();
    std::printf("%.3f %.17g\n", ns / (double(repeats) * double(s.q.size())), sink);
}
