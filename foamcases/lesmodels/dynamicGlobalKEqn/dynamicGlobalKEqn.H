/*---------------------------------------------------------------------------*\
    engine-les: project LES models for OpenFOAM v1912
-------------------------------------------------------------------------------
    Derived from OpenFOAM v1912 src/TurbulenceModels/turbulenceModels/LES/
    dynamicKEqn and kEqn:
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
    Foam::LESModels::dynamicGlobalKEqn

Description
    Dynamic one-equation eddy-viscosity model with domain-averaged
    coefficients (DOEMvw: after OpenFOAM 1.6 dynOneEqEddy, with a
    volume-weighted mean, M = 2 Delta (...), Ce from the test-scale
    dissipation and Ck clipped at 0; dynOneEqEddy is the 1.6 model itself).

    Sub-grid kinetic energy k from the transport equation of kEqn:
        ddt(k) + div(phi, k) - laplacian(nu + nut, k)
            = 2 nut (grad(U) && D) - Ce sqrt(k) k / Delta
        nut = Ck sqrt(k) Delta,   D = dev(symm(grad(U)))

    Ck from the Germano identity with the test filter F of width r Delta
    (r = filterRatio, 2 by default) and a least-squares fit over the whole
    domain:
        L  = dev(F(U U) - F(U) F(U))
        KK = max(0.5 (F(|U|^2) - |F(U)|^2), SMALL)    (resolved test-scale k)
        M  = 2 Delta (F(sqrt(k) D) - r sqrt(KK + F(k)) F(D))
        Ck = max(<L && M>/<M && M>, 0)
    <x> = gSum(V x)/gSum(V), the volume-weighted mean over all cells (and all
    processors), so Ck is one number per time step. With this sign of M
    (tau_dev = -2 Ck Delta sqrt(k) D), L = Ck M and Ck > 0 is dissipative; the
    form -<L M'>/<M' M'> gives the same with M' = -M.

    Ce from the dissipation of the test-scale energy (as dynamicKEqn's local
    formula), averaged the same way:
        Ce = max(<nuEff (F(|D|^2) - |F(D)|^2)> / <KK^1.5/(r Delta)>, 0)

    Guards: a zero denominator of Ck, or a zero numerator or denominator of
    Ce (no resolved test-scale motion, e.g. fluid at rest or plug flow), keeps
    the previous value (initially the dictionary Ck, Ce); a negative
    least-squares Ck is clipped to 0 (no backscatter).

    Ck is computed from the velocity and the new k at the end of correct(),
    so the written Ck is reproducible from the written U and k.

    Coefficients (dynamicGlobalKEqnCoeffs):
    \verbatim
        filter      simple;  // test filter (LESfilter), required
        filterRatio 2;       // test-filter width / Delta
        Ck          0.094;   // initial / fallback value
        Ce          1.048;   // initial / fallback value
        writeFields false;   // write volScalarFields Ck and Ce
    \endverbatim

SourceFiles
    dynamicGlobalKEqn.C

\*---------------------------------------------------------------------------*/

#ifndef dynamicGlobalKEqn_H
#define dynamicGlobalKEqn_H

#include "LESeddyViscosity.H"
#include "LESfilter.H"
#include "Switch.H"

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

namespace Foam
{
namespace LESModels
{

/*---------------------------------------------------------------------------*\
                     Class dynamicGlobalKEqn Declaration
\*---------------------------------------------------------------------------*/

template<class BasicTurbulenceModel>
class dynamicGlobalKEqn
:
    public LESeddyViscosity<BasicTurbulenceModel>
{
    // Private Member Functions

        //- No copy construct
        dynamicGlobalKEqn(const dynamicGlobalKEqn&) = delete;

        //- No copy assignment
        void operator=(const dynamicGlobalKEqn&) = delete;


protected:

    // Protected data

        volScalarField k_;

        //- Current global coefficient (Ce lives in LESeddyViscosity::Ce_)
        dimensionedScalar Ck_;

        //- Test-filter width / grid-filter width assumed in the identity
        scalar filterRatio_;

        autoPtr<LESfilter> filterPtr_;
        LESfilter& filter_;

        Switch writeFields_;

        //- The coefficients as fields (uniform), written when writeFields
        volScalarField CkField_;
        volScalarField CeField_;


    // Protected Member Functions

        //- Volume-weighted mean over the whole domain
        scalar domainMean(const volScalarField& f) const;

        //- Resolved test-scale kinetic energy, bounded below by SMALL
        tmp<volScalarField> KK() const;

        //- Update Ck from the Germano identity (uses U and k_)
        void updateCk(const volSymmTensorField& D, const volScalarField& KK);

        //- Update Ce from the test-scale dissipation (uses U and nut)
        void updateCe(const volSymmTensorField& D, const volScalarField& KK);

        void correctNut(const volSymmTensorField& D, const volScalarField& KK);

        virtual void correctNut();

        virtual tmp<fvScalarMatrix> kSource() const;

        void checkFilterRatio() const;

        void setWriteOption();


public:

    typedef typename BasicTurbulenceModel::alphaField alphaField;
    typedef typename BasicTurbulenceModel::rhoField rhoField;
    typedef typename BasicTurbulenceModel::transportModel transportModel;


    //- Runtime type information
    TypeName("dynamicGlobalKEqn");


    // Constructors

        dynamicGlobalKEqn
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
    virtual ~dynamicGlobalKEqn() = default;


    // Member Functions

        virtual bool read();

        //- Sub-grid kinetic energy
        virtual tmp<volScalarField> k() const
        {
            return k_;
        }

        //- Current global Ck
        scalar Ck() const
        {
            return Ck_.value();
        }

        //- Current global Ce
        scalar Ce() const
        {
            return this->Ce_.value();
        }

        tmp<volScalarField> DkEff() const
        {
            return tmp<volScalarField>
            (
                new volScalarField("DkEff", this->nut_ + this->nu())
            );
        }

        virtual void correct();
};


// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

} // End namespace LESModels
} // End namespace Foam

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

#ifdef NoRepository
    #include "dynamicGlobalKEqn.C"
#endif

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

#endif

// ************************************************************************* //
