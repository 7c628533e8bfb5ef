// States for the C++ peers of `make bench`: 3n numbers per line (q, qd, qdd), as table_bench.c reads them.
#pragma once
#include <Eigen/Core>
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
