// Writes the C source of Pinocchio's CppADCodeGen RNEA, and of each part of the dynamics, for
// `make bench`, so the peers are compiled into the same harness, with the same flags, as cstab's
// headers (no dlopen wrapper on the path).
// Usage: codegen_sources ROBOT.urdf OUTDIR [JOINT=VALUE ...]   (joints locked, as cstab --lock)
// The generated functions are void NAME_forward_zero(double const *const *in, double *const *out,
// struct LangCAtomicFun) with in[0] and out[0]:
//   rnea      (q, v, a) -> tau
//   gravity   q -> computeGeneralizedGravity(q)
//   crba      q -> M's upper triangle, row by row (CodeGenCRBA)
//   coriolis  (q, v) -> nonLinearEffects(q, v) of the model with gravity off: rnea(q, v, 0) - g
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

template <typename Generator>
void save(Generator &generator, const std::string &dir)
{
    generator.initLib();
    CppAD::cg::SaveFilesModelLibraryProcessor<double>::saveLibrarySourcesTo(*generator.library(), dir);
}

struct CrbaSources : pinocchio::CodeGenCRBA<double>
{
    explicit CrbaSources(const pinocchio::Model &model) : pinocchio::CodeGenCRBA<double>(model) {}
    CppAD::cg::ModelLibraryCSourceGen<double> *library() { return libcgen_ptr.get(); }
};

struct GravitySources : pinocchio::CodeGenBase<double>
{
    typedef pinocchio::CodeGenBase<double> Base;
    explicit GravitySources(const pinocchio::Model &model) : Base(model, model.nq, model.nv, "gravity", "cg_gravity")
    {
        build_jacobian = false;
    }
    void buildMap()
    {
        CppAD::Independent(ad_X);
        ad_q = ad_X.segment(0, ad_model.nq);
        ad_Y = pinocchio::computeGeneralizedGravity(ad_model, ad_data, ad_q);
        ad_fun.Dependent(ad_X, ad_Y);
        ad_fun.optimize("no_compare_op");
    }
    CppAD::cg::ModelLibraryCSourceGen<double> *library() { return libcgen_ptr.get(); }
};

struct CoriolisSources : pinocchio::CodeGenBase<double>
{
    typedef pinocchio::CodeGenBase<double> Base;
    explicit CoriolisSources(const pinocchio::Model &weightless)
    : Base(weightless, weightless.nq + weightless.nv, weightless.nv, "coriolis", "cg_coriolis")
    {
        build_jacobian = false;
    }
    void buildMap()
    {
        CppAD::Independent(ad_X);
        ad_q = ad_X.segment(0, ad_model.nq);
        ad_v = ad_X.segment(ad_model.nq, ad_model.nv);
        ad_Y = pinocchio::nonLinearEffects(ad_model, ad_data, ad_q, ad_v);
        ad_fun.Dependent(ad_X, ad_Y);
        ad_fun.optimize("no_compare_op");
    }
    CppAD::cg::ModelLibraryCSourceGen<double> *library() { return libcgen_ptr.get(); }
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
    CrbaSources crba(model);
    save(crba, argv[2]);
    GravitySources gravity(model);
    save(gravity, argv[2]);
    pinocchio::Model weightless = model;
    weightless.gravity.setZero();
    CoriolisSources coriolis(weightless);
    save(coriolis, argv[2]);
    return 0;
}
