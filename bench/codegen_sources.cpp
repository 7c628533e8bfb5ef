// Writes the C source of Pinocchio's CppADCodeGen RNEA, and of each part of the dynamics, for
// `make bench`, so the peers are compiled into the same harness, with the same flags, as cstab's
// headers (no dlopen wrapper on the path).
// Usage: codegen_sources ROBOT.urdf OUTDIR [--frame FRAME] [JOINT=VALUE ...]   (joints locked, as cstab --lock)
// The generated functions are void NAME_forward_zero(double const *const *in, double *const *out,
// struct LangCAtomicFun) with in[0] and out[0]:
//   rnea      (q, v, a) -> tau
//   gravity   q -> computeGeneralizedGravity(q)
//   crba      q -> M's upper triangle, row by row (CodeGenCRBA)
//   coriolis  (q, v) -> nonLinearEffects(q, v) of the model with gravity off: rnea(q, v, 0) - g
//   aba       (q, v, tau) -> qdd (CodeGenABA)
//   minv      q -> M^-1's upper triangle, row by row (CodeGenMinv: computeMinverse)
// or, with --frame FRAME, the kinematics of that frame instead (in the base frame, world-aligned axes):
//   pose_jacobian    q -> forwardKinematics + computeJointJacobians + updateFramePlacement +
//                    getFrameJacobian(LOCAL_WORLD_ALIGNED): oR_f (9, row-major), op_f (3) [m], then
//                    J (6 x nv, row-major: vx vy vz wx wy wz)
//   jacobian_dot_qd  (q, v) -> forwardKinematics(q, v, 0) + getFrameClassicalAcceleration(LOCAL_WORLD_ALIGNED):
//                    J̇ q̇ (6: linear [m/s²], then angular [rad/s²])
// and each again traced from the joint angles, as cstab's headers take them: pose_jacobian_angles (θ)
// and jacobian_dot_qd_angles (θ, v), θ [rad or m] one number a joint, a continuous joint's
// configuration (cos θ, sin θ) traced inside (CppAD's cos and sin: the generated source calls them, as
// it does for a revolute joint), the others' θ as q.
#include <pinocchio/codegen/cppadcg-algo.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <cstdio>
#include <stdexcept>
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

struct AbaSources : pinocchio::CodeGenABA<double>
{
    explicit AbaSources(const pinocchio::Model &model) : pinocchio::CodeGenABA<double>(model)
    {
        build_jacobian = false;
    }
    CppAD::cg::ModelLibraryCSourceGen<double> *library() { return libcgen_ptr.get(); }
};

struct MinvSources : pinocchio::CodeGenMinv<double>
{
    explicit MinvSources(const pinocchio::Model &model) : pinocchio::CodeGenMinv<double>(model) {}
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

// Pinocchio's configuration q (nq) of the joint angles theta (nv): a joint with one more number in q
// than in v (continuous: cos, sin) takes (cos theta, sin theta), the others theta itself.
template <typename ADModel, typename Vector>
typename ADModel::ConfigVectorType configuration(const ADModel &model, const Vector &theta)
{
    typename ADModel::ConfigVectorType q(model.nq);
    for (pinocchio::JointIndex j = 1; j < (pinocchio::JointIndex)model.njoints; ++j) {
        const int iq = model.idx_qs[j], iv = model.idx_vs[j], nq = model.nqs[j], nv = model.nvs[j];
        if (nq == 2 && nv == 1) {
            q[iq] = CppAD::cos(theta[iv]);
            q[iq + 1] = CppAD::sin(theta[iv]);
        } else if (nq == nv) {
            for (int k = 0; k < nq; ++k)
                q[iq + k] = theta[iv + k];
        } else {  // spherical, planar, free-flyer: no angles to take (cstab's chains have none)
            throw std::invalid_argument("codegen_sources: joint " + model.names[j] + " has no joint angles");
        }
    }
    return q;
}

// What a frame's traced function reads first: with `angles`, the nv joint angles (configuration()
// maps them to q); else Pinocchio's configuration itself, nq numbers.
int configuration_inputs(const pinocchio::Model &model, bool angles) { return angles ? model.nv : model.nq; }

// q of the traced inputs X, as configuration_inputs lays them out.
template <typename ADModel, typename Vector>
typename ADModel::ConfigVectorType traced_configuration(const ADModel &model, const Vector &X, bool angles)
{
    if (angles)
        return configuration(model, X.segment(0, model.nv));
    return X.segment(0, model.nq);
}

// A frame function's name: `part`, with "_angles" where it reads the joint angles.
std::string frame_function(const std::string &part, bool angles) { return angles ? part + "_angles" : part; }

struct PoseJacobianSources : pinocchio::CodeGenBase<double>
{
    typedef pinocchio::CodeGenBase<double> Base;
    PoseJacobianSources(const pinocchio::Model &model, pinocchio::FrameIndex frame, bool angles)
    : Base(model, configuration_inputs(model, angles), 12 + 6 * model.nv, frame_function("pose_jacobian", angles),
           "cg_" + frame_function("pose_jacobian", angles)),
      frame(frame), angles(angles)
    {
        build_jacobian = false;
    }
    void buildMap()
    {
        CppAD::Independent(ad_X);
        ad_q = traced_configuration(ad_model, ad_X, angles);
        pinocchio::forwardKinematics(ad_model, ad_data, ad_q);
        pinocchio::computeJointJacobians(ad_model, ad_data, ad_q);
        const auto &placement = pinocchio::updateFramePlacement(ad_model, ad_data, frame);
        Eigen::Matrix<ADScalar, 6, Eigen::Dynamic> J(6, ad_model.nv);
        J.setZero();
        pinocchio::getFrameJacobian(ad_model, ad_data, frame, pinocchio::LOCAL_WORLD_ALIGNED, J);
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c)
                ad_Y[3 * r + c] = placement.rotation()(r, c);
            ad_Y[9 + r] = placement.translation()[r];
        }
        for (int r = 0; r < 6; ++r)
            for (int c = 0; c < ad_model.nv; ++c)
                ad_Y[12 + r * ad_model.nv + c] = J(r, c);
        ad_fun.Dependent(ad_X, ad_Y);
        ad_fun.optimize("no_compare_op");
    }
    CppAD::cg::ModelLibraryCSourceGen<double> *library() { return libcgen_ptr.get(); }
    pinocchio::FrameIndex frame;
    bool angles;
};

struct JacobianDotQdSources : pinocchio::CodeGenBase<double>
{
    typedef pinocchio::CodeGenBase<double> Base;
    JacobianDotQdSources(const pinocchio::Model &model, pinocchio::FrameIndex frame, bool angles)
    : Base(model, configuration_inputs(model, angles) + model.nv, 6, frame_function("jacobian_dot_qd", angles),
           "cg_" + frame_function("jacobian_dot_qd", angles)),
      frame(frame), angles(angles)
    {
        build_jacobian = false;
    }
    void buildMap()
    {
        CppAD::Independent(ad_X);
        ad_q = traced_configuration(ad_model, ad_X, angles);
        ad_v = ad_X.segment(ad_X.size() - ad_model.nv, ad_model.nv);
        pinocchio::forwardKinematics(ad_model, ad_data, ad_q, ad_v, ADTangentVectorType::Zero(ad_model.nv));
        ad_Y = pinocchio::getFrameClassicalAcceleration(ad_model, ad_data, frame, pinocchio::LOCAL_WORLD_ALIGNED)
                   .toVector();
        ad_fun.Dependent(ad_X, ad_Y);
        ad_fun.optimize("no_compare_op");
    }
    CppAD::cg::ModelLibraryCSourceGen<double> *library() { return libcgen_ptr.get(); }
    pinocchio::FrameIndex frame;
    bool angles;
};

int main(int argc, char **argv)
{
    if (argc < 3) {
        std::fprintf(stderr, "usage: codegen_sources URDF OUTDIR [--frame FRAME] [JOINT=VALUE ...]\n");
        return 2;
    }
    pinocchio::Model full;
    pinocchio::urdf::buildModel(argv[1], full);
    Eigen::VectorXd q = pinocchio::neutral(full);
    std::vector<pinocchio::JointIndex> locked;
    std::string frame;
    for (int i = 3; i < argc; ++i) {
        const std::string item(argv[i]);
        if (item == "--frame" && i + 1 < argc) {
            frame = argv[++i];
            continue;
        }
        const std::size_t eq = item.find('=');
        const pinocchio::JointIndex id = full.getJointId(item.substr(0, eq));
        q[full.idx_qs[id]] = std::stod(item.substr(eq + 1));
        locked.push_back(id);
    }
    const pinocchio::Model model = locked.empty() ? full : pinocchio::buildReducedModel(full, locked, q);
    if (!frame.empty()) {
        if (!model.existFrame(frame)) {
            std::fprintf(stderr, "codegen_sources: no frame %s\n", frame.c_str());
            return 2;
        }
        for (const bool angles : {false, true}) {
            PoseJacobianSources pose(model, model.getFrameId(frame), angles);
            save(pose, argv[2]);
            JacobianDotQdSources jdot(model, model.getFrameId(frame), angles);
            save(jdot, argv[2]);
        }
        return 0;
    }
    RneaSources(model).save(argv[2]);
    CrbaSources crba(model);
    save(crba, argv[2]);
    GravitySources gravity(model);
    save(gravity, argv[2]);
    pinocchio::Model weightless = model;
    weightless.gravity.setZero();
    CoriolisSources coriolis(weightless);
    save(coriolis, argv[2]);
    AbaSources aba(model);
    save(aba, argv[2]);
    MinvSources minv(model);
    save(minv, argv[2]);
    return 0;
}
