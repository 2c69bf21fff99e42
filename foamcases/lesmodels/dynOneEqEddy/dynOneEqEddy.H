/*---------------------------------------------------------------------------*\
    engine-les: project LES models for OpenFOAM v1912
-------------------------------------------------------------------------------
    Written for OpenFOAM v1912 after OpenFOAM 1.6 / 1.7
    src/turbulenceModels/incompressible/LES/dynOneEqEddy and v1912
    src/TurbulenceModels/turbulenceModels/LES/kEqn:
        Copyright (C) 1991-2010 OpenCFD Ltd.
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
    Foam::LESModels::dynOneEqEddy

Description
    OpenFOAM 1.6 dynOneEqEddy (DOEM) for v1912: dynamic one-equation
    eddy-viscosity model with coefficients averaged over the whole domain.

    With the default coefficients it computes what the 1.6 class computed:
        ddt(k) + div(phi, k) - laplacian(nu + nut, k)
            = 2 nut |D|^2 - ce sqrt(k) k / Delta
        nut = ck sqrt(k) Delta,   D = symm(grad(U))

        KK = 0.5 (F(|U|^2) - |F(U)|^2)
        L  = dev(F(U U) - F(U) F(U))
        M  = Delta (F(sqrt(k) D) - 2 sqrt(KK + F(k)) F(D))
        ck = <L && M> / <M && M>                    (0 if <M && M> <= VSMALL)

        m  = (KK + F(k))^1.5 / (2 Delta) - F(k^1.5) / Delta
        e  = 2 Delta ck (F(sqrt(k) |D|^2) - 2 sqrt(KK + F(k)) |F(D)|^2)
        ce = <e m> / <m m>                          (0 if <m m> <= VSMALL)

    with <x> = average(x), the arithmetic mean over all cells of all
    processors, F the test filter, and no clipping. One step: ce (and the ck
    it contains) from the k before the solve; the k equation relaxed, solved
    and bounded below by kMin; ck again from the new k, and nut.

    Options switch, one at a time, to the choices of dynamicGlobalKEqn:
    \verbatim
        filter      simple;       // test filter (LESfilter), required
        average     cells;        // cells (1.6) | volume: gSum(V x)/gSum(V)
        MFactor     1;            // M = MFactor Delta (...): 1 (1.6) | 2
        CeFormula   leastSquares; // leastSquares (1.6) | dissipation:
                                  // <nuEff (F(|D|^2) - |F(D)|^2)>
                                  //   / <max(KK, SMALL)^1.5 / (2 Delta)>
        clipCk      off;          // on: ck = max(ck, 0)
        limitNuEff  off;          // on: nut = max(nut, -nu), so nu + nut >= 0
        writeFields false;        // write ck and ce as uniform fields
    \endverbatim

    limitNuEff is a guard the 1.6 class lacked: with a negative ck, nut < 0
    and nu + nut can be negative (anti-diffusion in the momentum and k
    equations). It is off by default; on, the log counts the cells it limits.

    The written Ck is the ck of nut (from the written U and k); the written
    Ce is the ce of this step's k equation (from the written U and the k of
    the previous step). The log shows both each step.

    epsilon() is LESeddyViscosity's, with the dictionary Ce, as 1.6's
    GenEddyVisc::epsilon() used its constant ce.

SourceFiles
    dynOneEqEddy.C

\*---------------------------------------------------------------------------*/

#ifndef dynOneEqEddy_H
#define dynOneEqEddy_H

#include "LESeddyViscosity.H"
#include "LESfilter.H"
#include "Switch.H"

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

namespace Foam
{
namespace LESModels
{

/*---------------------------------------------------------------------------*\
                        Class dynOneEqEddy Declaration
\*---------------------------------------------------------------------------*/

template<class BasicTurbulenceModel>
class dynOneEqEddy
:
    public LESeddyViscosity<BasicTurbulenceModel>
{
    // Private Member Functions

        //- No copy construct
        dynOneEqEddy(const dynOneEqEddy&) = delete;

        //- No copy assignment
        void operator=(const dynOneEqEddy&) = delete;


protected:

    // Protected data

        volScalarField k_;

        autoPtr<LESfilter> filterPtr_;
        LESfilter& filter_;

        //- Domain mean: true volume-weighted, false arithmetic over cells
        bool volumeAverage_;

        //- Factor of M (1: OpenFOAM 1.6; 2: tau = -2 nut D at both levels)
        scalar MFactor_;

        //- Ce from the test-scale dissipation instead of least squares
        bool dissipationCe_;

        //- Clip ck at 0
        Switch clipCk_;

        //- Bound nut below by -nu (not in 1.6)
        Switch limitNuEff_;

        //- Cells where the last correctNut bounded nut (all processors)
        label nLimited_;

        Switch writeFields_;

        //- ck of nut and ce of the last k equation
        scalar ck_;
        scalar ce_;

        //- The coefficients as uniform fields, written when writeFields
        volScalarField CkField_;
        volScalarField CeField_;


    // Protected Member Functions

        //- The domain mean <f> (all cells, all processors)
        scalar mean(const volScalarField& f) const;

        //- Resolved test-scale kinetic energy 0.5 (F(|U|^2) - |F(U)|^2)
        tmp<volScalarField> KK() const;

        //- ck from U and the current k
        scalar ck(const volSymmTensorField& D, const volScalarField& KK) const;

        //- ce from U, the current k and nut, and ck
        scalar ce
        (
            const volSymmTensorField& D,
            const volScalarField& KK,
            const scalar ck
        ) const;

        void correctNut(const volSymmTensorField& D, const volScalarField& KK);

        virtual void correctNut();

        //- Read the options from the coefficient dictionary
        void readOptions();


public:

    typedef typename BasicTurbulenceModel::alphaField alphaField;
    typedef typename BasicTurbulenceModel::rhoField rhoField;
    typedef typename BasicTurbulenceModel::transportModel transportModel;


    //- Runtime type information
    TypeName("dynOneEqEddy");


    // Constructors

        dynOneEqEddy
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
    virtual ~dynOneEqEddy() = default;


    // Member Functions

        virtual bool read();

        //- Sub-grid kinetic energy
        virtual tmp<volScalarField> k() const
        {
            return k_;
        }

        //- ck of the current nut
        scalar Ck() const
        {
            return ck_;
        }

        //- ce of the last k equation
        scalar CeDynamic() const
        {
            return ce_;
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
    #include "dynOneEqEddy.C"
#endif

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

#endif

// ************************************************************************* //
