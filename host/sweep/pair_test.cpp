// Host entry point of the SPEC 5 pair test; the method lives in sweep/hd/hd_pair_test.hpp,
// shared with the CUDA sweep kernel.
#include "sweep/pair_test.hpp"

#include "sweep/hd/hd_pair_test.hpp"
#include "sweep/hd/hd_pose.hpp"

namespace cadmate {

PairResult test_pair(const PartGeometry& A, const RigidTransform& TA, const PartGeometry& B, const RigidTransform& TB,
                     const PairTolerance& tol) {
    return hd::test_pair(view(A), to_hd(TA), view(B), to_hd(TB), tol);
}

PairResult test_pair_at_pose(const PartGeometry& X, const double pose[6], const PartGeometry& Y, const hd::Rigid& TY,
                             const PairTolerance& tol) {
    return hd::test_pair(view(X), hd::pose_rigid(pose), view(Y), TY, tol);
}

hd::PieceResult pair_piece(const PartGeometry& A, const PartGeometry& B, const hd::PairSplit& split,
                           const PairTolerance& tol, int direction, hd::PairEntry entry) {
    return hd::run_pair_piece(view(A), view(B), split, tol, direction, entry);
}

}  // namespace cadmate
