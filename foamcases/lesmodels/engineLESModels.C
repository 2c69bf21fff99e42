/*---------------------------------------------------------------------------*\
    engine-les: project LES models for OpenFOAM v1912
-------------------------------------------------------------------------------
    Derived from OpenFOAM v1912 src/TurbulenceModels/incompressible/
    turbulentTransportModels/turbulentTransportModels.C:
        Copyright (C) 2011-2016 OpenFOAM Foundation
        Copyright (C) 2019 OpenCFD Ltd.
    Modifications:
        Copyright (C) 2026 engine-les contributors
-------------------------------------------------------------------------------
License
    SPDX-License-Identifier: GPL-3.0-or-later

    This program is free software: you can redistribute it and/or modify it
    under the terms of the GNU General Public License as published by the
    Free Software Foundation, either version 3 of the License, or (at your
    option) any later version.

    This program is distributed in the hope that it will be useful, but
    WITHOUT ANY WARRANTY; without even the implied warranty of MERCHANTABILITY
    or FITNESS FOR A PARTICULAR PURPOSE.  See the GNU General Public License
    for more details.

    You should have received a copy of the GNU General Public License along
    with this program.  If not, see <http://www.gnu.org/licenses/>.


Description
    Instantiates the project's LES models for incompressible flow
    (pisoFoam, pimpleFoam): dynOneEqEddy (DOEM, OpenFOAM 1.6's model),
    dynamicGlobalKEqn (DOEMvw) and mixedScale (MSM).
    Load with  libs ("/abs/path/libengineLESModels.so");  in controlDict.

\*---------------------------------------------------------------------------*/

#include "turbulentTransportModels.H"

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

#include "dynamicGlobalKEqn.H"
makeLESModel(dynamicGlobalKEqn);

#include "mixedScale.H"
makeLESModel(mixedScale);

#include "dynOneEqEddy.H"
makeLESModel(dynOneEqEddy);

// ************************************************************************* //
