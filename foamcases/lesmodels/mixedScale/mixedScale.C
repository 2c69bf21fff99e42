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

\*---------------------------------------------------------------------------*/

#include "mixedScale.H"
#include "fvOptions.H"
#include "fvcCurl.H"

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

namespace Foam
{
namespace LESModels
{

// * * * * * * * * * * * * Protected Member Functions  * * * * * * * * * * * //

template<class BasicTurbulenceModel>
void mixedScale<BasicTurbulenceModel>::checkAlpha() const
{
    if (alpha_.value() < 0 || alpha_.value() > 1)
    {
        FatalIOErrorInFunction(this->coeffDict())
            << "alpha = " << alpha_.value() << " is outside [0, 1]"
            << exit(FatalIOError);
    }
}


template<class BasicTurbulenceModel>
const dictionary& mixedScale<BasicTurbulenceModel>::withDefaultFilter
(
    dictionary& dict
)
{
    dict.lookupOrAddDefault<word>("filter", "simple");
    return dict;
}


template<class BasicTurbulenceModel>
void mixedScale<BasicTurbulenceModel>::setWriteOption()
{
    kt_.writeOpt() = writeFields_ ? IOobject::AUTO_WRITE : IOobject::NO_WRITE;
}


template<class BasicTurbulenceModel>
void mixedScale<BasicTurbulenceModel>::correctNut()
{
    const volVectorField& U = this->U_;

    kt_ = 0.5*magSqr(U - filter_(U));

    // Vorticity form: |curl U|, not the strain-rate magnitude
    const volScalarField magOmega(mag(fvc::curl(U)));

    this->nut_ =
        Cm_
       *pow(magOmega, alpha_)
       *pow(kt_, 0.5*(1.0 - alpha_))
       *pow(this->delta(), 1.0 + alpha_);

    this->nut_.correctBoundaryConditions();
    fv::options::New(this->mesh_).correct(this->nut_);

    BasicTurbulenceModel::correctNut();
}


// * * * * * * * * * * * * * * * * Constructors  * * * * * * * * * * * * * * //

template<class BasicTurbulenceModel>
mixedScale<BasicTurbulenceModel>::mixedScale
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

    Cm_
    (
        dimensioned<scalar>::lookupOrAddToDict
        (
            "Cm",
            this->coeffDict_,
            0.06
        )
    ),

    alpha_
    (
        dimensioned<scalar>::lookupOrAddToDict
        (
            "alpha",
            this->coeffDict_,
            0.5
        )
    ),

    // The test filter defaults to simpleFilter when none is given
    filterPtr_
    (
        LESfilter::New(this->mesh_, withDefaultFilter(this->coeffDict_))
    ),
    filter_(filterPtr_()),

    writeFields_
    (
        this->coeffDict_.template lookupOrAddDefault<Switch>
        (
            "writeFields",
            false
        )
    ),

    kt_
    (
        IOobject
        (
            // Registered as "k": what k() returns, so that function objects and
            // post-processing find the sub-grid energy estimate under the usual name
            IOobject::groupName("k", this->alphaRhoPhi_.group()),
            this->runTime_.timeName(),
            this->mesh_,
            IOobject::NO_READ,
            IOobject::NO_WRITE
        ),
        this->mesh_,
        dimensionedScalar(sqr(dimVelocity), Zero)
    )
{
    checkAlpha();
    setWriteOption();

    if (type == typeName)
    {
        this->printCoeffs(type);
    }
}


// * * * * * * * * * * * * * * * Member Functions  * * * * * * * * * * * * * //

template<class BasicTurbulenceModel>
bool mixedScale<BasicTurbulenceModel>::read()
{
    if (LESeddyViscosity<BasicTurbulenceModel>::read())
    {
        Cm_.readIfPresent(this->coeffDict());
        alpha_.readIfPresent(this->coeffDict());
        checkAlpha();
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
void mixedScale<BasicTurbulenceModel>::correct()
{
    if (!this->turbulence_)
    {
        return;
    }

    LESeddyViscosity<BasicTurbulenceModel>::correct();

    correctNut();
}


// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

} // End namespace LESModels
} // End namespace Foam

// ************************************************************************* //
