// Fixed-size types of the 8-DoF arm + telescopic axis (paper Sec. IV, Apparatus:
// 7 revolute joints of the DLR MIRO plus the prismatic DLR telescopic linear axis).
// Everything on the 1 kHz path uses these, never dynamic Eigen types.
#pragma once

#include <Eigen/Core>

namespace avf::robot {

inline constexpr int kDof = 8;            // joints of the arm + linear axis
inline constexpr int kTrocarDim = 4;      // trocar task: 3 positions + rotation about the tool axis
inline constexpr int kTcpDim = 3;         // tool-tip task: position
inline constexpr int kStackDim = kTrocarDim + kTcpDim;

using VectorJ = Eigen::Matrix<double, kDof, 1>;
using MatrixJ = Eigen::Matrix<double, kDof, kDof>;
using Jacobian6 = Eigen::Matrix<double, 6, kDof>;   // rows: v (3), omega (3)
using JacobianTrocar = Eigen::Matrix<double, kTrocarDim, kDof>;
using JacobianTcp = Eigen::Matrix<double, kTcpDim, kDof>;
using JacobianStack = Eigen::Matrix<double, kStackDim, kDof>;
using Vector4 = Eigen::Matrix<double, 4, 1>;
using Matrix4 = Eigen::Matrix<double, 4, 4>;

}  // namespace avf::robot
