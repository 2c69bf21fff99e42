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

\*---------------------------------------------------------------------------*/

#include "dynamicGlobalKEqn.H"
#include "fvOptions.H"
#include "bound.H"

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

namespace Foam
{
namespace LESModels
{

// * * * * * * * * * * * * Protected Member Functions  * * * * * * * * * * * //

template<class BasicTurbulenceModel>
scalar dynamicGlobalKEqn<BasicTurbulenceModel>::domainMean
(
    const volScalarField& f
) const
{
    // Volume weighting: on a graded mesh an arithmetic cell mean would
    // over-weight the small near-wall cells. gSum makes it parallel-safe.
    const scalarField& V = this->mesh_.V().field();
    return gSum(V*f.primitiveField())/gSum(V);
}


template<class BasicTurbulenceModel>
tmp<volScalarField> dynamicGlobalKEqn<BasicTurbulenceModel>::KK() const
{
    tmp<volScalarField> tKK
    (
        0.5*(filter_(magSqr(this->U_)) - magSqr(filter_(this->U_)))
    );
    tKK.ref().max(dimensionedScalar("small", tKK().dimensions(), SMALL));
    return tKK;
}


template<class BasicTurbulenceModel>
void dynamicGlobalKEqn<BasicTurbulenceModel>::updateCk
(
    const volSymmTensorField& D,
    const volScalarField& KK
)
{
    const volVectorField& U = this->U_;

    // Germano identity: L = T - F(tau), deviatoric parts, with
    // tau = -2 Ck Delta sqrt(k) D and T = -2 Ck (r Delta) sqrt(KK + F(k)) F(D),
    // r = filterRatio (test-filter width / grid width, 2 by default)
    const volSymmTensorField LL(dev(filter_(sqr(U)) - sqr(filter_(U))));

    const volSymmTensorField MM
    (
        2.0*this->delta()
       *(
            filter_(sqrt(k_)*D)
          - filterRatio_*sqrt(KK + filter_(k_))*filter_(D)
        )
    );

    const scalar LM = domainMean(LL && MM);
    const scalar MM2 = domainMean(magSqr(MM));

    // A vanishing denominator means no resolved test-scale strain: keep the
    // previous value rather than dividing 0 by 0.
    if (MM2 > VSMALL)
    {
        Ck_.value() = max(LM/MM2, scalar(0));
    }

    CkField_ == Ck_;
}


template<class BasicTurbulenceModel>
void dynamicGlobalKEqn<BasicTurbulenceModel>::updateCe
(
    const volSymmTensorField& D,
    const volScalarField& KK
)
{
    // Dissipation of the test-scale energy, as v1912 dynamicKEqn::Ce but
    // with the domain mean instead of the local simpleFilter smoothing.
    const scalar num = domainMean
    (
        this->nuEff()*(filter_(magSqr(D)) - magSqr(filter_(D)))
    );
    const scalar den = domainMean(pow(KK, 1.5)/(filterRatio_*this->delta()));

    // num >= 0 for a filter with positive weights; num = 0 (no resolved
    // strain) or den = 0 carries no information: keep the previous value.
    if (num > 0 && den > VSMALL)
    {
        this->Ce_.value() = num/den;
    }

    CeField_ == this->Ce_;
}


template<class BasicTurbulenceModel>
void dynamicGlobalKEqn<BasicTurbulenceModel>::correctNut
(
    const volSymmTensorField& D,
    const volScalarField& KK
)
{
    updateCk(D, KK);

    this->nut_ = Ck_*sqrt(k_)*this->delta();
    this->nut_.correctBoundaryConditions();
    fv::options::New(this->mesh_).correct(this->nut_);

    BasicTurbulenceModel::correctNut();
}


template<class BasicTurbulenceModel>
void dynamicGlobalKEqn<BasicTurbulenceModel>::correctNut()
{
    const volSymmTensorField D(dev(symm(fvc::grad(this->U_))));
    correctNut(D, KK());
}


template<class BasicTurbulenceModel>
tmp<fvScalarMatrix> dynamicGlobalKEqn<BasicTurbulenceModel>::kSource() const
{
    return tmp<fvScalarMatrix>
    (
        new fvScalarMatrix
        (
            k_,
            dimVolume*this->rho_.dimensions()*k_.dimensions()/dimTime
        )
    );
}


template<class BasicTurbulenceModel>
void dynamicGlobalKEqn<BasicTurbulenceModel>::checkFilterRatio() const
{
    if (filterRatio_ <= 1)
    {
        FatalIOErrorInFunction(this->coeffDict())
            << "filterRatio = " << filterRatio_
            << ": the test filter must be wider than the grid filter"
            << exit(FatalIOError);
    }
}


template<class BasicTurbulenceModel>
void dynamicGlobalKEqn<BasicTurbulenceModel>::setWriteOption()
{
    const IOobject::writeOption w =
        writeFields_ ? IOobject::AUTO_WRITE : IOobject::NO_WRITE;
    CkField_.writeOpt() = w;
    CeField_.writeOpt() = w;
}


// * * * * * * * * * * * * * * * * Constructors  * * * * * * * * * * * * * * //

template<class BasicTurbulenceModel>
dynamicGlobalKEqn<BasicTurbulenceModel>::dynamicGlobalKEqn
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

    Ck_
    (
        dimensioned<scalar>::lookupOrAddToDict
        (
            "Ck",
            this->coeffDict_,
            0.094
        )
    ),

    filterRatio_
    (
        this->coeffDict_.template lookupOrAddDefault<scalar>
        (
            "filterRatio",
            2.0
        )
    ),

    filterPtr_(LESfilter::New(this->mesh_, this->coeffDict())),
    filter_(filterPtr_()),

    writeFields_
    (
        this->coeffDict_.template lookupOrAddDefault<Switch>
        (
            "writeFields",
            false
        )
    ),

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
        Ck_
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
        this->Ce_
    )
{
    bound(k_, this->kMin_);
    checkFilterRatio();
    setWriteOption();

    if (type == typeName)
    {
        this->printCoeffs(type);
    }
}


// * * * * * * * * * * * * * * * Member Functions  * * * * * * * * * * * * * //

template<class BasicTurbulenceModel>
bool dynamicGlobalKEqn<BasicTurbulenceModel>::read()
{
    // The dictionary Ck and Ce are only start / fallback values: keep the
    // current dynamic ones when the dictionary is re-read.
    const dimensionedScalar Ce0(this->Ce_);

    if (LESeddyViscosity<BasicTurbulenceModel>::read())
    {
        this->Ce_ = Ce0;
        this->coeffDict().readIfPresent("filterRatio", filterRatio_);
        checkFilterRatio();
        filter_.read(this->coeffDict());
        writeFields_ =
            this->coeffDict().template getOrDefault<Switch>
            (
                "writeFields",
                false
            );
        setWriteOption();

        return true;
    }

    return false;
}


template<class BasicTurbulenceModel>
void dynamicGlobalKEqn<BasicTurbulenceModel>::correct()
{
    if (!this->turbulence_)
    {
        return;
    }

    // Local references
    const alphaField& alpha = this->alpha_;
    const rhoField& rho = this->rho_;
    const surfaceScalarField& alphaRhoPhi = this->alphaRhoPhi_;
    const volVectorField& U = this->U_;
    volScalarField& nut = this->nut_;
    fv::options& fvOptions(fv::options::New(this->mesh_));

    LESeddyViscosity<BasicTurbulenceModel>::correct();

    volScalarField divU(fvc::div(fvc::absolute(this->phi(), U)));

    tmp<volTensorField> tgradU(fvc::grad(U));
    const volSymmTensorField D(dev(symm(tgradU())));
    const volScalarField G(this->GName(), 2.0*nut*(tgradU() && D));
    tgradU.clear();

    const volScalarField KK(this->KK());

    updateCe(D, KK);

    tmp<fvScalarMatrix> kEqn
    (
        fvm::ddt(alpha, rho, k_)
      + fvm::div(alphaRhoPhi, k_)
      - fvm::laplacian(alpha*rho*DkEff(), k_)
    ==
        alpha*rho*G
      - fvm::SuSp((2.0/3.0)*alpha*rho*divU, k_)
      - fvm::Sp(this->Ce_*alpha*rho*sqrt(k_)/this->delta(), k_)
      + kSource()
      + fvOptions(alpha, rho, k_)
    );

    kEqn.ref().relax();
    fvOptions.constrain(kEqn.ref());
    solve(kEqn);
    fvOptions.correct(k_);
    bound(k_, this->kMin_);

    // Ck from the new k, so that the written Ck matches the written U and k
    correctNut(D, KK);

    Info<< this->type() << ": Ck = " << Ck_.value()
        << ", Ce = " << this->Ce_.value() << endl;
}


// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

} // End namespace LESModels
} // End namespace Foam

// ************************************************************************* //
