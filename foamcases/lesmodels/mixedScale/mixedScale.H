/*---------------------------------------------------------------------------*\
    engine-les: project LES models for OpenFOAM v1912
-------------------------------------------------------------------------------
    Derived from OpenFOAM v1912 src/TurbulenceModels/turbulenceModels/LES/
    Smagorinsky and dynamicKEqn:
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

Class
    Foam::LESModels::mixedScale

Description
    Mixed-scale eddy-viscosity model (MSM), vorticity form; algebraic (no
    transport equation).

        nut = Cm |omega|^alpha kt^((1 - alpha)/2) Delta^(1 + alpha)
        omega = curl(U)                       (resolved vorticity)
        kt = 0.5 |U - F(U)|^2                 (test-filter kinetic energy)

    F is the test filter (LESfilter, simpleFilter by default). alpha = 1
    gives a vorticity-based Smagorinsky-type model, alpha = 0 a model built
    on the test-filter energy only (Bardina-like scale).

    References:
    \verbatim
        Sagaut, P. (2006). Large Eddy Simulation for Incompressible Flows,
        3rd ed., Springer (mixed-scale model, Sec. 5.3).
        Lenormand, E., Sagaut, P., Ta Phuoc, L. (2000). Large eddy
        simulation of subsonic and supersonic channel flow at moderate
        Reynolds number. Int. J. Numer. Meth. Fluids 32, 369-406.
    \endverbatim

    k() returns kt: the energy of the smallest resolved scales stands in for
    the sub-grid energy (scale-similarity assumption). The field is registered
    (and written, with writeFields) under the name k; no k file is read.
    epsilon() is the LESeddyViscosity one, Ce kt^1.5/Delta.

    Coefficients (mixedScaleCoeffs) and defaults:
    \verbatim
        Cm          0.06;    // literature value for alpha = 1/2
        alpha       0.5;     // in [0, 1]
        filter      simple;  // test filter
        writeFields false;   // write kt (as the volScalarField k)
    \endverbatim

SourceFiles
    mixedScale.C

\*---------------------------------------------------------------------------*/

#ifndef mixedScale_H
#define mixedScale_H

#include "LESeddyViscosity.H"
#include "LESfilter.H"
#include "Switch.H"

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

namespace Foam
{
namespace LESModels
{

/*---------------------------------------------------------------------------*\
                         Class mixedScale Declaration
\*---------------------------------------------------------------------------*/

template<class BasicTurbulenceModel>
class mixedScale
:
    public LESeddyViscosity<BasicTurbulenceModel>
{
    // Private Member Functions

        //- No copy construct
        mixedScale(const mixedScale&) = delete;

        //- No copy assignment
        void operator=(const mixedScale&) = delete;


protected:

    // Protected data

        dimensionedScalar Cm_;
        dimensionedScalar alpha_;

        autoPtr<LESfilter> filterPtr_;
        LESfilter& filter_;

        Switch writeFields_;

        //- Test-filter kinetic energy 0.5 |U - F(U)|^2
        volScalarField kt_;


    // Protected Member Functions

        void checkAlpha() const;

        //- The test filter defaults to simpleFilter when none is given
        static const dictionary& withDefaultFilter(dictionary& dict);

        void setWriteOption();

        //- Update kt and nut from the current U
        virtual void correctNut();


public:

    typedef typename BasicTurbulenceModel::alphaField alphaField;
    typedef typename BasicTurbulenceModel::rhoField rhoField;
    typedef typename BasicTurbulenceModel::transportModel transportModel;


    //- Runtime type information
    TypeName("mixedScale");


    // Constructors

        mixedScale
        (
            const alphaField& alpha,
            const rhoField& rho,
            const volVectorField& U,
            const surfaceScalarField& alphaRhoPhi,
            const surfaceScalarField& phi,
            const transportModel& transport,
            const word& propertiesName = turbulenceModel::propertiesName,
            const word& type = typeName
        );


    //- Destructor
    virtual ~mixedScale() = default;


    // Member Functions

        virtual bool read();

        //- Estimate of the sub-grid kinetic energy: kt
        virtual tmp<volScalarField> k() const
        {
            return kt_;
        }

        virtual void correct();
};


// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

} // End namespace LESModels
} // End namespace Foam

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

#ifdef NoRepository
    #include "mixedScale.C"
#endif

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

#endif

// ************************************************************************* //
