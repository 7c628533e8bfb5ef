// Writes the C source of Pinocchio's CppADCodeGen RNEA for `make bench`, so the peer is compiled
// into the same harness, with the same flags, as cstab's headers (no dlopen wrapper on the path).
// Usage: codegen_sources ROBOT.urdf OUTDIR [JOINT=VALUE ...]   (joints locked, as cstab --lock)
// The generated function is void rnea_forward_zero(double const *const *in, double *const *out,
// struct LangCAtomicFun), in[0] = (q, v, a) and out[0] = tau.
#include <pinocchio/codegen/cppadcg-algo.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <cstdio>
#include <string>
#include <vector>

struct RneaSources : pinocchio::CodeGenRNEA<double>
{
    explicit RneaSources(const pinocchio::Model &model) : pinocchio::CodeGenRNEA<double>(model)
    {
        build_jacobian = false;
    }
    void save(const std::string &dir)
    {
        initLib();
        CppAD::cg::SaveFilesModelLibraryProcessor<double>::saveLibrarySourcesTo(*libcgen_ptr, dir);
    }
};

int main(int argc, char **argv)
{
    if (argc < 3) {
        std::fprintf(stderr, "usage: codegen_sources URDF OUTDIR [JOINT=VALUE ...]\n");
        return 2;
    }
    pinocchio::Model full;
    pinocchio::urdf::buildModel(argv[1], full);
    Eigen::VectorXd q = pinocchio::neutral(full);
    std::vector<pinocchio::JointIndex> locked;
    for (int i = 3; i < argc; ++i) {
        const std::string item(argv[i]);
        const std::size_t eq = item.find('=');
        const pinocchio::JointIndex id = full.getJointId(item.substr(0, eq));
        q[full.idx_qs[id]] = std::stod(item.substr(eq + 1));
        locked.push_back(id);
    }
    const pinocchio::Model model = locked.empty() ? full : pinocchio::buildReducedModel(full, locked, q);
    RneaSources(model).save(argv[2]);
    return 0;
}
