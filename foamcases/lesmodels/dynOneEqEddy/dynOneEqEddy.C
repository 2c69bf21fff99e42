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

\*---------------------------------------------------------------------------*/

#include "dynOneEqEddy.H"
#include "fvOptions.H"
#include "bound.H"

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

namespace Foam
{
namespace LESModels
{

// * * * * * * * * * * * * Protected Member Functions  * * * * * * * * * * * //

template<class BasicTurbulenceModel>
scalar dynOneEqEddy<BasicTurbulenceModel>::mean(const volScalarField& f) const
{
    if (volumeAverage_)
    {
        const scalarField& V = this->mesh_.V().field();
        return gSum(V*f.primitiveField())/gSum(V);
    }

    // OpenFOAM's average(): gAverage of the cell values
    return gAverage(f.primitiveField());
}


template<class BasicTurbulenceModel>
tmp<volScalarField> dynOneEqEddy<BasicTurbulenceModel>::KK() const
{
    return 0.5*(filter_(magSqr(this->U_)) - magSqr(filter_(this->U_)));
}


template<class BasicTurbulenceModel>
scalar dynOneEqEddy<BasicTurbulenceModel>::ck
(
    const volSymmTensorField& D,
    const volScalarField& KK
) const
{
    const volVectorField& U = this->U_;

    const volSymmTensorField LL(dev(filter_(sqr(U)) - sqr(filter_(U))));

    const volSymmTensorField MM
    (
        MFactor_*this->delta()
       *(filter_(sqrt(k_)*D) - 2.0*sqrt(KK + filter_(k_))*filter_(D))
    );

    const scalar MMMM = mean(magSqr(MM));

    scalar c = 0;
    if (MMMM > VSMALL)
    {
        c = mean(LL && MM)/MMMM;
    }

    return clipCk_ ? max(c, scalar(0)) : c;
}


template<class BasicTurbulenceModel>
scalar dynOneEqEddy<BasicTurbulenceModel>::ce
(
    const volSymmTensorField& D,
    const volScalarField& KK,
    const scalar ck
) const
{
    if (dissipationCe_)
    {
        // v1912 dynamicKEqn's formula, with its lower bound of KK, averaged
        const volScalarField KKb
        (
            max(KK, dimensionedScalar("small", KK.dimensions(), SMALL))
        );
        const scalar den = mean(pow(KKb, 1.5)/(2.0*this->delta()));

        if (den > VSMALL)
        {
            return mean
            (
                this->nuEff()*(filter_(magSqr(D)) - magSqr(filter_(D)))
            )/den;
        }

        return 0;
    }

    const volScalarField mm
    (
        pow(KK + filter_(k_), 1.5)/(2.0*this->delta())
      - filter_(pow(k_, 1.5))/this->delta()
    );

    const scalar mmmm = mean(magSqr(mm));

    if (mmmm > VSMALL)
    {
        const volScalarField ee
        (
            2.0*this->delta()*ck
           *(
                filter_(sqrt(k_)*magSqr(D))
              - 2.0*sqrt(KK + filter_(k_))*magSqr(filter_(D))
            )
        );

        return mean(ee*mm)/mmmm;
    }

    return 0;
}


template<class BasicTurbulenceModel>
void dynOneEqEddy<BasicTurbulenceModel>::correctNut
(
    const volSymmTensorField& D,
    const volScalarField& KK
)
{
    ck_ = ck(D, KK);
    CkField_ == dimensionedScalar("Ck", dimless, ck_);

    this->nut_ = ck_*sqrt(k_)*this->delta();

    nLimited_ = 0;
    if (limitNuEff_)
    {
        const volScalarField nu(this->nu());
        const scalarField& nuI = nu.primitiveField();
        scalarField& nutI = this->nut_.primitiveFieldRef();
        forAll(nutI, celli)
        {
            if (nutI[celli] < -nuI[celli])
            {
                nutI[celli] = -nuI[celli];
                ++nLimited_;
            }
        }
        reduce(nLimited_, sumOp<label>());
    }

    this->nut_.correctBoundaryConditions();
    fv::options::New(this->mesh_).correct(this->nut_);

    BasicTurbulenceModel::correctNut();
}


template<class BasicTurbulenceModel>
void dynOneEqEddy<BasicTurbulenceModel>::correctNut()
{
    correctNut(symm(fvc::grad(this->U_)), KK());
}


template<class BasicTurbulenceModel>
void dynOneEqEddy<BasicTurbulenceModel>::readOptions()
{
    const dictionary& dict = this->coeffDict();

    const word avg(dict.getOrDefault<word>("average", "cells"));
    if (avg != "cells" && avg != "volume")
    {
        FatalIOErrorInFunction(dict)
            << "average " << avg << ": expected cells or volume"
            << exit(FatalIOError);
    }
    volumeAverage_ = (avg == "volume");

    MFactor_ = dict.getOrDefault<scalar>("MFactor", 1);
    if (MFactor_ <= 0)
    {
        FatalIOErrorInFunction(dict)
            << "MFactor " << MFactor_ << ": must be > 0"
            << exit(FatalIOError);
    }

    const word ceForm(dict.getOrDefault<word>("CeFormula", "leastSquares"));
    if (ceForm != "leastSquares" && ceForm != "dissipation")
    {
        FatalIOErrorInFunction(dict)
            << "CeFormula " << ceForm
            << ": expected leastSquares or dissipation"
            << exit(FatalIOError);
    }
    dissipationCe_ = (ceForm == "dissipation");

    clipCk_ = dict.getOrDefault<Switch>("clipCk", false);
    limitNuEff_ = dict.getOrDefault<Switch>("limitNuEff", false);
    writeFields_ = dict.getOrDefault<Switch>("writeFields", false);

    const IOobject::writeOption w =
        writeFields_ ? IOobject::AUTO_WRITE : IOobject::NO_WRITE;
    CkField_.writeOpt() = w;
    CeField_.writeOpt() = w;
}


// * * * * * * * * * * * * * * * * Constructors  * * * * * * * * * * * * * * //

template<class BasicTurbulenceModel>
dynOneEqEddy<BasicTurbulenceModel>::dynOneEqEddy
(
    const alphaField& alpha,
    const rhoField& rho,
    const volVectorField& U,
    const surfaceScalarField& alphaRhoPhi,
    const surfaceScalarField& phi,
    const transportModel& transport,
    const word& propertiesName,
    const word& type
)
:
    LESeddyViscosity<BasicTurbulenceModel>
    (
        type,
        alpha,
        rho,
        U,
        alphaRhoPhi,
        phi,
        transport,
        propertiesName
    ),

    k_
    (
        IOobject
        (
            IOobject::groupName("k", this->alphaRhoPhi_.group()),
            this->runTime_.timeName(),
            this->mesh_,
            IOobject::MUST_READ,
            IOobject::AUTO_WRITE
        ),
        this->mesh_
    ),

    filterPtr_(LESfilter::New(this->mesh_, this->coeffDict())),
    filter_(filterPtr_()),

    volumeAverage_(false),
    MFactor_(1),
    dissipationCe_(false),
    clipCk_(false),
    limitNuEff_(false),
    nLimited_(0),
    writeFields_(false),
    ck_(0),
    ce_(0),

    CkField_
    (
        IOobject
        (
            IOobject::groupName("Ck", this->alphaRhoPhi_.group()),
            this->runTime_.timeName(),
            this->mesh_,
            IOobject::NO_READ,
            IOobject::NO_WRITE
        ),
        this->mesh_,
        dimensionedScalar(dimless, Zero)
    ),

    CeField_
    (
        IOobject
        (
            IOobject::groupName("Ce", this->alphaRhoPhi_.group()),
            this->runTime_.timeName(),
            this->mesh_,
            IOobject::NO_READ,
            IOobject::NO_WRITE
        ),
        this->mesh_,
        dimensionedScalar(dimless, Zero)
    )
{
    bound(k_, this->kMin_);
    readOptions();

    if (type == typeName)
    {
        this->printCoeffs(type);
    }
}


// * * * * * * * * * * * * * * * Member Functions  * * * * * * * * * * * * * //

template<class BasicTurbulenceModel>
bool dynOneEqEddy<BasicTurbulenceModel>::read()
{
    if (LESeddyViscosity<BasicTurbulenceModel>::read())
    {
        filter_.read(this->coeffDict());
        readOptions();

        return true;
    }

    return false;
}


template<class BasicTurbulenceModel>
void dynOneEqEddy<BasicTurbulenceModel>::correct()
{
    if (!this->turbulence_)
    {
        return;
    }

    // Local references
    const alphaField& alpha = this->alpha_;
    const rhoField& rho = this->rho_;
    const surfaceScalarField& alphaRhoPhi = this->alphaRhoPhi_;
    volScalarField& nut = this->nut_;
    fv::options& fvOptions(fv::options::New(this->mesh_));

    LESeddyViscosity<BasicTurbulenceModel>::correct();

    // D is the full strain rate, not its deviatoric part, as in 1.6
    const volSymmTensorField D(symm(fvc::grad(this->U_)));
    const volScalarField G(this->GName(), 2.0*nut*magSqr(D));
    const volScalarField KK(this->KK());

    // ce, with the ck it contains, from the k before the solve
    const scalar ck0 = ck(D, KK);
    ce_ = ce(D, KK, ck0);
    CeField_ == dimensionedScalar("Ce", dimless, ce_);

    tmp<fvScalarMatrix> kEqn
    (
        fvm::ddt(alpha, rho, k_)
      + fvm::div(alphaRhoPhi, k_)
      - fvm::laplacian(alpha*rho*DkEff(), k_)
    ==
        alpha*rho*G
      - fvm::Sp(ce_*alpha*rho*sqrt(k_)/this->delta(), k_)
      + fvOptions(alpha, rho, k_)
    );

    kEqn.ref().relax();
    fvOptions.constrain(kEqn.ref());
    solve(kEqn);
    fvOptions.correct(k_);
    bound(k_, this->kMin_);

    // ck again, from the new k
    correctNut(D, KK);

    Info<< this->type() << ": Ck = " << ck_ << ", Ce = " << ce_
        << " (Ck before the k equation " << ck0 << ")";
    if (limitNuEff_)
    {
        Info<< ", nut limited to -nu in " << nLimited_ << " cells";
    }
    Info<< endl;
}


// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

} // End namespace LESModels
} // End namespace Foam

// ************************************************************************* //
